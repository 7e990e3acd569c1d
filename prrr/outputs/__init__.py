"""What a study leaves behind: tables (CSV/JSON, written and read), figures, video and the report.

These modules only draw or write typed results (:mod:`prrr.results`); running things is
:mod:`prrr.pipeline`'s job.
"""
