"""Loaded at interpreter start-up where tests/audit is on PYTHONPATH (the tiny pipeline run of tests/conftest.py):
with NERFPIPE_AUDIT_DIR set, records every file a stage process opens, and writes them with the process's argv to
<dir>/<pid>.json at exit (tests/test_undeclared_inputs.py compares them with each stage's deps and outs)."""
import os

if os.environ.get("NERFPIPE_AUDIT_DIR"):
    import atexit
    import json
    import sys

    _opened: dict[str, bool] = {}         # absolute path -> opened for writing at least once
    _WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC

    def _hook(event, args):
        if event != "open":
            return
        path, mode, flags = (tuple(args) + (None, None))[:3]
        if isinstance(path, int):
            return
        if mode is None and (not os.path.isabs(os.fsdecode(path)) or (flags or 0) & os.O_DIRECTORY):
            return      # os.open of a folder, or relative to a dir_fd we cannot see (shutil.rmtree's walk)
        try:
            path = os.path.abspath(os.fsdecode(path))
        except (TypeError, ValueError):
            return
        writes = any(c in mode for c in "wax+") if isinstance(mode, str) else bool((flags or 0) & _WRITE_FLAGS)
        _opened[path] = _opened.get(path, False) or writes

    def _dump():
        record = {"argv": sys.argv, "cwd": os.getcwd(),
                  "opened": [{"path": p, "write": w} for p, w in sorted(_opened.items())]}
        folder = os.environ["NERFPIPE_AUDIT_DIR"]
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, f"{os.getpid()}.json"), "w") as fh:
            json.dump(record, fh)

    sys.addaudithook(_hook)
    atexit.register(_dump)
