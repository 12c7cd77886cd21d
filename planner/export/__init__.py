"""Plan outputs: ``forms.npz`` (``forms``), ``report.json`` (``report``), ``stripes.obj`` with
its material and texture (``obj``) and the ``stripes.png`` picture (``render``)."""

from planner.export.forms import KEYS, FormsFileError, PlanForms, read_forms, write_forms

__all__ = ["KEYS", "FormsFileError", "PlanForms", "read_forms", "write_forms"]
