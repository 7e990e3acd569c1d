"""prrr: analysis and physics-validated simulation of 3-RRR and 3-PRRR planar parallel manipulators."""
