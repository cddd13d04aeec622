"""``eventlog view``: recordings and results files as one rerun recording (see ``convert``)."""

from eventlog.view.convert import ViewStats, convert

__all__ = ["ViewStats", "convert"]
