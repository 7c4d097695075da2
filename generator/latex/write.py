"""Writing the document: derivation.tex, and derivation.pdf by pdflatex, moved into place."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any, Callable

from ..errors import BuildError
from .render import document


PDFLATEX_TIMEOUT = 300          # [s] per pdflatex run


def write_document(robot: str, out: str | Path | None = None, symbolic: bool = False,
                   base: str | None = None, tip: str | None = None,
                   progress: Callable[[str], Any] | None = None,
                   base_parameters: bool = False) -> tuple[Path, Path | None]:
    """Write derivation.tex (and derivation.pdf where pdflatex is installed) for ``robot``.

    robot: a name in robots/ or a path to a description file. out: the folder that holds
    builds, as for ``generate`` (default generated/ or $ROBOTGEN_GENERATED_DIR); the files go
    to out/<robot name>/. Returns (tex path, pdf path or None when pdflatex is missing).
    Files are written to a temporary name and moved into place; a pdflatex failure raises
    BuildError with the end of its log and leaves no PDF behind. base_parameters: add the
    section of the base parameters (render.document).
    """
    from ..arguments import build_arguments
    from ..build import folder_name, generated_dir
    from ..robots import read
    build_arguments("write_document", robot, base, tip, out, symbolic=symbolic,
                    base_parameters=base_parameters)
    say = progress or (lambda message: None)
    chain = read(robot, base, tip)
    say(f"latex: deriving {chain.name} ({'symbolic' if symbolic else 'numeric'} parameters)")
    text = document(chain, symbolic, base_parameters)
    # The document belongs to the build it describes: the same folder (build.folder_name), and
    # a rebuild of the same description keeps it (emit.KEPT_ACROSS_REBUILDS).
    folder = (Path(out) if out is not None else generated_dir()) / folder_name(chain, base, tip)
    folder.mkdir(parents=True, exist_ok=True)
    tex_path = folder / "derivation.tex"
    pdf_path = folder / "derivation.pdf"
    _atomic_write(tex_path, text)
    say(f"latex: wrote {tex_path} ({len(text) // 1024} KiB)")
    pdflatex = shutil.which("pdflatex")
    if pdflatex is None:
        if pdf_path.exists():
            pdf_path.unlink()       # a PDF of an older derivation would not match the .tex
        say("latex: pdflatex not found; no PDF (install texlive-latex-base)")
        return tex_path, None
    with tempfile.TemporaryDirectory(prefix="robotgen-latex-") as tmp:
        pdf = compile_pdf(text, Path(tmp), pdflatex)
        part = folder / ".derivation.pdf.part"
        shutil.copyfile(pdf, part)
        os.replace(part, pdf_path)
    say(f"latex: wrote {pdf_path}")
    return tex_path, pdf_path


def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def compile_pdf(text: str, workdir: Path, pdflatex: str = "pdflatex") -> Path:
    """Run pdflatex (non-interactive, halting on the first error) on ``text`` in ``workdir``
    until cross references settle; returns the PDF path or raises BuildError with the log."""
    tex = workdir / "derivation.tex"
    tex.write_text(text, encoding="utf-8")
    cmd = [pdflatex, "-interaction=nonstopmode", "-halt-on-error", "-no-shell-escape",
           "-file-line-error", tex.name]
    log_path = workdir / "derivation.log"
    for run in range(3):
        try:
            proc = subprocess.run(cmd, cwd=workdir, stdin=subprocess.DEVNULL, capture_output=True,
                                  timeout=PDFLATEX_TIMEOUT)
        except subprocess.TimeoutExpired:
            raise BuildError(f"pdflatex took longer than {PDFLATEX_TIMEOUT} s on the derivation; "
                             f"no PDF written") from None
        log = log_path.read_text(errors="replace") if log_path.exists() else proc.stdout.decode(errors="replace")
        if proc.returncode != 0 or not (workdir / "derivation.pdf").exists():
            raise BuildError(f"pdflatex failed (exit {proc.returncode}); no PDF written. "
                             f"End of the log:\n{_log_tail(log)}")
        if run >= 1 and "Rerun to get" not in log and "Label(s) may have changed" not in log:
            break
    return workdir / "derivation.pdf"


def _log_tail(log: str, lines: int = 30) -> str:
    rows = log.splitlines()
    first_error = next((k for k, r in enumerate(rows) if r.startswith("!") or ":" in r and " error" in r.lower()), None)
    if first_error is not None:
        return "\n".join(rows[max(0, first_error - 5):first_error + lines])
    return "\n".join(rows[-lines:])
