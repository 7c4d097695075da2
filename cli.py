"""Command line of the robot dynamics generator.

    python cli.py generate ROBOT [--base LINK] [--tip LINK] [--out DIR] [--force]
    python cli.py check ROBOT [--samples N] [--seed S]
    python cli.py latex ROBOT [--symbolic] [--out DIR]
    python cli.py list
plus the controller experiments (demo, track, servo, compare) from controllers/commands.py.
ROBOT is a name in robots/ or a path to a .yaml or .urdf description.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError("must be a whole number >= 1")
    return value


def _natural(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError("must be a whole number >= 0")
    return value


def _robot_args(p: argparse.ArgumentParser, out_help: str) -> None:
    p.add_argument("robot", metavar="ROBOT", help="name in robots/ or path to a .yaml/.urdf file")
    p.add_argument("--base", metavar="LINK", help="base link of a URDF chain")
    p.add_argument("--tip", metavar="LINK", help="tip link of a URDF chain")
    p.add_argument("--out", metavar="DIR", help=out_help)
    p.add_argument("--inertia-check", choices=("strict", "semidefinite"), default=None,
                   help="inertia validation: strict (default; triangle inequality) or "
                        "semidefinite (only moments >= 0); wins over a YAML's inertia_check key")


def cmd_generate(args: argparse.Namespace) -> int:
    from generator.build import generate
    result = generate(args.robot, base=args.base, tip=args.tip, out=args.out, force=args.force)
    ops = {k: v.operations for k, v in result.manifest.functions.items()}
    print(f"{result.chain.name}: {result.chain.n} joints -> {result.folder}"
          f"{' (up to date, reused)' if result.reused else ''}")
    print("operations: " + ", ".join(f"{k} {v}" for k, v in ops.items()))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from generator.check import check
    report = check(args.robot, base=args.base, tip=args.tip, out=args.out, samples=args.samples,
                   seed=args.seed)
    print(report.table())
    return 0 if report.passed else 1


def cmd_latex(args: argparse.Namespace) -> int:
    from generator.latex import write_document
    tex, pdf = write_document(args.robot, out=args.out, symbolic=args.symbolic, base=args.base,
                              tip=args.tip)
    print(f"wrote {tex}")
    print(f"wrote {pdf}" if pdf else "pdflatex not found: no PDF (apt-get install texlive-latex-base)")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from generator.robots import available, read, robots_dir
    from generator.errors import GeneratorError
    names = available()
    if not names:
        print(f"no robots in {robots_dir()}")
        return 0
    width = max(len(n) for n in names)
    for name in names:
        try:
            chain = read(name)
            what = f"{chain.n} joints, {chain.kind}, {chain.base_link} -> {chain.tip_link}"
        except GeneratorError as exc:
            what = f"INVALID: {exc}"
        print(f"{name:<{width}}  {what}")
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cli.py", description="Symbolic-to-code robot dynamics generator")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    g = sub.add_parser("generate", help="derive, emit and compile the dynamics of a robot")
    _robot_args(g, "folder for builds (default generated/)")
    g.add_argument("--force", action="store_true", help="rebuild even if up to date")
    g.set_defaults(func=cmd_generate)
    c = sub.add_parser("check", help="check a robot's generated functions against finite differences")
    _robot_args(c, "folder for builds (default generated/)")
    c.add_argument("--samples", type=_positive, default=20, help="random states (default 20)")
    c.add_argument("--seed", type=_natural, default=0, help="random seed (default 0)")
    c.set_defaults(func=cmd_check)
    t = sub.add_parser("latex", help="write the derivation as LaTeX (and PDF with pdflatex)")
    _robot_args(t, "folder for builds: writes DIR/<robot>/derivation.tex (default generated/)")
    t.add_argument("--symbolic", action="store_true", help="parameters as symbols, not numbers")
    t.set_defaults(func=cmd_latex)
    ls = sub.add_parser("list", help="list the robots in robots/")
    ls.set_defaults(func=cmd_list)
    try:
        from controllers.commands import add_commands
    except ImportError:
        add_commands = None
    if add_commands is not None:
        add_commands(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from generator.errors import GeneratorError
    args = parser().parse_args(argv)
    from generator.robots import inertia_check_default
    try:
        with inertia_check_default(getattr(args, "inertia_check", None)):
            return int(args.func(args) or 0)
    except GeneratorError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
