"""JupyterLab's settings for this checkout (`jupyter lab --config=jupyter_server_config.py
docs/notebooks`, from the repository's root): the notebooks of docs/notebooks are saved without
their outputs and execution counts, as they are committed, so that a student working in the
checkout keeps their code and the repository stays clean (the outputs stay in the open tab and
come back when the cells run)."""

from pathlib import Path

NOTEBOOKS = (Path(__file__).resolve().parent / "docs" / "notebooks").resolve()


def clear_outputs(model, path, contents_manager=None, **kwargs):
    """A pre-save hook: a notebook under docs/notebooks loses its outputs before it is written."""
    if model.get("type") != "notebook" or not isinstance(model.get("content"), dict):
        return
    root = Path(getattr(contents_manager, "root_dir", "") or ".").resolve()
    if NOTEBOOKS not in (root / path).resolve().parents:
        return
    for cell in model["content"].get("cells", []):
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
        metadata = cell.get("metadata", {})
        metadata.pop("execution", None)  # JupyterLab's timing of the last run


c = get_config()  # noqa: F821 - Jupyter's config loader defines it
c.FileContentsManager.pre_save_hook = clear_outputs
