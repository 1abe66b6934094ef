"""MkDocs hook: the executed gallery. A page line ``<!-- EXAMPLE: 01_name.py -->`` becomes that
notebook of ``examples/`` (jupytext percent format) as page text: its markdown cells as Markdown,
two heading levels down (under the page's ``## `` heading for it), its code cells as Python
blocks, each followed by what it printed and the figures and pages it wrote.

The notebooks run when the site is built, each as a plain script (``python NAME.py``: a fresh
interpreter in an empty folder, no display), as CI runs them (tests/test_examples.py), so the
outputs on the site are this build's. A notebook that fails fails the build. To preview the
text without running them (``mkdocs serve`` while writing), set ``DOCS_GALLERY=off``.
"""

from __future__ import annotations

import logging
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from mkdocs.structure.files import File

log = logging.getLogger("mkdocs.hooks.examples")
ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
MARKER = re.compile(r"^<!-- EXAMPLE: (\S+\.py) -->$", re.M)
CELL = re.compile(r"^# %%(?: \[(markdown)\])?[^\n]*$", re.M)
#: Printed before each code cell when the notebook runs, then the cell's number and the files in
#: the folder (separated by SEP), so the output and the files can be told apart cell by cell.
START, SEP = "\x1e", "\x1f"
#: What ``display(HTML(...))`` prints outside Jupyter: the page it shows is linked instead.
DISPLAY_STUB = re.compile(r"^<IPython\.core\.display\.\w+ object>$", re.M)
GALLERY = "gallery"  # where the written files go on the site
SHOWN = {".png": "image", ".svg": "image", ".html": "page"}
TIMEOUT_S = 600


def cells(source: str) -> list[tuple[str, str]]:
    """(kind, text) of each cell, kind "markdown" or "code"; the jupytext header is dropped."""
    parts = CELL.split(source)
    out = []
    for kind, body in zip(parts[1::2], parts[2::2]):
        body = body.strip("\n")
        if kind == "markdown":
            body = "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in body.splitlines())
        if body.strip():
            out.append((kind or "code", body))
    return out


def instrumented(source: str) -> str:
    """``source`` with a marker printed before each code cell and at the end (by the main process
    only: spawned workers import the file as ``__mp_main__``)."""
    marker = ('if __name__ == "__main__": print({start!r} + {sep!r}.join([str({k})] + '
              'sorted(__import__("os").listdir("."))), flush=True)')
    parts = CELL.split(source)
    out, k = [parts[0]], 0
    for kind, body in zip(parts[1::2], parts[2::2]):
        out.append(f"# %% [{kind}]" if kind else "# %%")
        if not kind:
            out.append("\n" + marker.format(start=START, sep=SEP, k=k))
            k += 1
        out.append(body)
    out.append("\n" + marker.format(start=START, sep=SEP, k=k) + "\n")
    return "".join(out)


@dataclass
class CellOutput:
    """What one code cell printed and the files it wrote."""

    text: str = ""
    files: list[str] = field(default_factory=list)


def split_output(stdout: str) -> list[CellOutput]:
    """The instrumented run's stdout as one CellOutput per code cell."""
    chunks = stdout.split(START)[1:]
    listed = [chunk.split("\n", 1)[0].split(SEP)[1:] for chunk in chunks]
    outputs = []
    for i, chunk in enumerate(chunks[:-1]):
        text = chunk.split("\n", 1)[1] if "\n" in chunk else ""
        new = [f for f in listed[i + 1] if f not in listed[i]]
        outputs.append(CellOutput(DISPLAY_STUB.sub("", text).strip("\n"), new))
    return outputs


def run_notebook(name: str, workdir: Path) -> list[CellOutput]:
    """Run ``examples/name`` as a script in ``workdir`` (empty): its output cell by cell."""
    script = workdir.parent / "scripts" / name  # outside workdir, so its listing is what the run wrote
    script.parent.mkdir(exist_ok=True)
    script.write_text(instrumented((EXAMPLES / name).read_text(encoding="utf-8")), encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    src = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join([src] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    proc = subprocess.run([sys.executable, str(script)], cwd=workdir, env=env, capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    if proc.returncode != 0:
        raise RuntimeError(f"docs: examples/{name} exited {proc.returncode}:\n{proc.stderr[-3000:]}")
    return split_output(proc.stdout)


def _outputs_markdown(name: str, output: CellOutput) -> str:
    blocks = []
    if output.text.strip():
        blocks.append(f"```text\n{output.text}\n```")
    for file in output.files:
        kind = SHOWN.get(Path(file).suffix)
        uri = f"{GALLERY}/{Path(name).stem}/{file}"
        if kind == "image":
            blocks.append(f"![{file}, written by the cell above]({uri})")
        elif kind == "page":
            blocks.append(f"[Open `{file}`]({uri}), the page the cell above wrote.")
    return "\n\n".join(blocks)


def render(name: str, outputs: list[CellOutput] | None) -> str:
    """The notebook ``examples/name`` as Markdown, each code cell followed by its outputs."""
    path = EXAMPLES / name
    if not path.is_file():
        raise FileNotFoundError(f"docs: <!-- EXAMPLE: {name} --> names no file in examples/")
    blocks, k = [], 0
    for kind, body in cells(path.read_text(encoding="utf-8")):
        if kind == "markdown":
            blocks.append(re.sub(r"^(#+) ", r"##\1 ", body, flags=re.M))
            continue
        blocks.append(f"```python\n{body}\n```")
        if outputs is not None and k < len(outputs) and (shown := _outputs_markdown(name, outputs[k])):
            blocks.append(shown)
        k += 1
    source = f"`examples/{name}` ([how to run it](#running-them))"
    return "\n\n".join(blocks[:1] + [source] + blocks[1:]) + "\n"


_state: dict = {}


def on_files(files, config):
    """Run every notebook a page names and add what they wrote to the site."""
    _state["outputs"] = {}
    if os.environ.get("DOCS_GALLERY", "").lower() == "off":
        log.info("DOCS_GALLERY=off: the examples are shown without running them")
        return files
    names = sorted({n for page in Path(config["docs_dir"]).rglob("*.md")
                    for n in MARKER.findall(page.read_text(encoding="utf-8"))})
    with tempfile.TemporaryDirectory(prefix="inertial_dr_gallery_") as tmp:
        for name in names:
            workdir = Path(tmp) / Path(name).stem
            workdir.mkdir()
            outputs = run_notebook(name, workdir)
            _state["outputs"][name] = outputs
            for output in outputs:
                for file in output.files:
                    if Path(file).suffix in SHOWN:
                        files.append(File.generated(config, f"{GALLERY}/{workdir.name}/{file}",
                                                    content=(workdir / file).read_bytes()))
    return files


def on_page_markdown(markdown, page, **kwargs):
    return MARKER.sub(lambda m: render(m.group(1), _state.get("outputs", {}).get(m.group(1))), markdown)
