"""Command line of the robot dynamics generator (installed as ``robot-dyngen``).

    robot-dyngen generate ROBOT [--base LINK] [--tip LINK] [--out DIR] [--force]
    robot-dyngen check ROBOT [--samples N] [--seed S]
    robot-dyngen latex ROBOT [--symbolic] [--base-parameters] [--out DIR]
    robot-dyngen export ROBOT --out DIR
    robot-dyngen list [ROBOT | FILE.urdf]
    robot-dyngen excite ROBOT [--period S] [--harmonics K] [--samples N] [--out DIR]
    robot-dyngen identify ROBOT --data FILE [--friction | --no-friction] [--weights auto|none] [--out DIR]
plus the controller experiments (demo, track, servo, compare) from controllers/commands.py
and the optimal-control examples (mpc, trajopt) from controllers/mpc.py and controllers/trajopt.py.
``python cli.py ...`` in a source checkout and ``python -m generator ...`` run the same main.
ROBOT is a name in robots/ or a path to a .yaml or .urdf description.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import Sequence

from generator.argtypes import number, seed, whole

PROG = "robot-dyngen"
POSITIVE_FLOAT = number(0, above=True)   # durations, radii, tolerances: finite and > 0
# Optimal control sizes: the NLP holds every shooting interval's states, controls and RK4
# graph at once, so its size and IPOPT's time grow with them; these bounds keep a mistyped
# value from building a problem of millions of intervals (minutes of graph building and GBs).
HORIZON = whole(1, 1000)             # mpc --horizon: receding-horizon steps
INTERVALS = whole(1, 1000)           # trajopt --intervals: shooting intervals
CLOSED_LOOP_STEPS = whole(1, 100_000)  # mpc --steps: one NLP solve each
SOLVER_ITERATIONS = whole(1, 100_000)  # IPOPT max_iter
STEP_S = number(0, 1.0, above=True)       # mpc --dt: control period [s]
MOVE_S = number(0, 1000.0, above=True)    # trajopt --duration [s]
TOLERANCE = number(0, 1.0, above=True)    # IPOPT tol


def _robot_args(p: argparse.ArgumentParser, out_help: str) -> None:
    p.add_argument("robot", metavar="ROBOT", help="name in robots/ or path to a .yaml/.urdf file")
    p.add_argument("--base", metavar="LINK", help="base link of a URDF chain")
    p.add_argument("--tip", metavar="LINK", help="tip link of a URDF chain")
    p.add_argument("--out", metavar="DIR", help=out_help)
    p.add_argument("--xacro", action="store_true",
                   help="expand the file with xacro (also implied by a .xacro suffix); xacro "
                        "evaluates the file's own expressions, so use it only on files you trust")
    p.add_argument("--package-path", metavar="NAME=DIR", action="append", default=[],
                   help="folder of package NAME for a xacro file's $(find NAME) / package://NAME "
                        "(repeatable)")
    p.add_argument("--inertia-check", choices=("strict", "semidefinite"), default=None,
                   help="inertia validation: strict (default; triangle inequality) or "
                        "semidefinite (only moments >= 0); wins over a YAML's inertia_check key")


def cmd_generate(args: argparse.Namespace) -> int:
    from generator.build import generate
    result = generate(args.robot, base=args.base, tip=args.tip, out=args.out, force=args.force,
                      verbose=False)      # progress comes through the logger (see main)
    ops = {k: v.operations for k, v in result.manifest.functions.items()}
    print(f"{result.chain.name}: {result.chain.n} joints -> {result.folder}"
          f"{' (up to date, reused)' if result.reused else ''}")
    print("operations: " + ", ".join(f"{k} {v}" for k, v in ops.items()))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from generator.check import check
    groups = tuple(g for g, on in (("parameters", args.parameters),
                                   ("derivatives", args.derivatives)) if on)
    report = check(args.robot, base=args.base, tip=args.tip, out=args.out, samples=args.samples,
                   seed=args.seed, verbose=False, groups=groups)
    print(report.table())
    return 0 if report.passed else 1


def cmd_latex(args: argparse.Namespace) -> int:
    from generator.latex import write_document
    tex, pdf = write_document(args.robot, out=args.out, symbolic=args.symbolic, base=args.base,
                              tip=args.tip, base_parameters=args.base_parameters)
    print(f"wrote {tex}")
    print(f"wrote {pdf}" if pdf else "pdflatex not found: no PDF (apt-get install texlive-latex-base)")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return _list_one(args.robot, args.xacro)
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


def _list_one(robot: str, xacro: bool = False) -> int:
    """One description: a URDF's, xacro's or MJCF's tree (links, joints, chains), or a chain's
    joints. Each format is read by its own reader (an MJCF or xacro file is not YAML)."""
    from generator.robots import described_file, effective_source_options, load_yaml, read, resolve
    path = resolve(robot)
    suffix = path.suffix.lower()
    packages, xacro = effective_source_options(None, xacro)
    if xacro or suffix == ".xacro":
        from generator.xacro_input import parse_xacro
        _print_tree(_urdf_tree(parse_xacro(path, {k: Path(v) for k, v in packages.items()})))
        return 0
    if suffix == ".xml":
        _print_tree(_mjcf_tree(path))
        return 0
    urdf = path if suffix == ".urdf" else None
    if urdf is None:
        data = load_yaml(path)
        if isinstance(data.get("urdf"), str):
            urdf = described_file(path, data["urdf"], "urdf")
    if urdf is None:
        chain = read(path)
        print(f"{path}: {chain.kind} chain, {chain.n} joints {chain.base_link} -> {chain.tip_link}")
        for name in chain.joint_names:
            print(f"  {name}")
        return 0
    from generator.urdf import parse_urdf
    _print_tree(_urdf_tree(parse_urdf(urdf)))
    return 0


class _Tree:
    """What `list` prints of a tree-shaped description: its heading, root, and for each link
    (body) the joints below it as (joint name, type, moving?, child link)."""

    def __init__(self, heading: str, root: str,
                 children: dict[str, list[tuple[str, str, bool, str]]]) -> None:
        self.heading, self.root, self.children = heading, root, children


def _urdf_tree(tree) -> _Tree:  # type: ignore[no-untyped-def]
    from generator.urdf import MOVING
    moving = sum(j.type in MOVING for j in tree.joints.values())
    children = {link: [(name, tree.joints[name].type, tree.joints[name].type in MOVING,
                        tree.joints[name].child) for name in names]
                for link, names in tree.children.items()}
    return _Tree(f"{tree.source}: robot {tree.name!r:.200}, {len(tree.links)} links, "
                 f"{len(tree.joints)} joints ({moving} moving)", tree.root, children)


def _mjcf_tree(path: Path) -> _Tree:
    """An MJCF file's bodies as links (compiled by MuJoCo); a body's joints, in MuJoCo's order,
    lead to it (several joints of one body: the body is the child of the last)."""
    from generator.mjcf import body_names, compile_model, joint_names, joint_type
    model = compile_model(path)
    bodies, joints = body_names(model), joint_names(model)
    children: dict[str, list[tuple[str, str, bool, str]]] = {b: [] for b in bodies}
    for b in range(1, model.nbody):
        first, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        kinds = [joint_type(model, j) for j in range(first, first + count)]
        children[bodies[int(model.body_parentid[b])]].append(
            (", ".join(joints[first:first + count]) or "(welded)", ", ".join(kinds) or "fixed",
             any(k in ("hinge", "slide") for k in kinds), bodies[b]))
    return _Tree(f"{path}: MJCF model, {model.nbody} bodies (world included), {model.njnt} joints",
                 bodies[0], children)


LIST_INDENT_MAX = 40     # levels of indentation `list` draws; deeper levels print their depth


def _print_tree(tree: _Tree) -> None:
    """The tree from the root (iteratively: a chain of thousands of links is no recursion) and
    the chains from the root to every leaf."""
    print(tree.heading)
    print("links and joints (tree from the root; joint [type] -> child link):")

    def line(depth: int, text: str) -> None:
        if depth <= LIST_INDENT_MAX:
            print(f"  {'  ' * depth}{text}")
        else:
            print(f"  {'  ' * LIST_INDENT_MAX}[{depth}] {text}")

    stack = [("link", tree.root, 0)]          # pre-order, without recursion
    while stack:
        kind, text, depth = stack.pop()
        line(depth, text)
        if kind == "link":
            for name, jtype, _, child in reversed(tree.children[text]):
                stack.append(("link", child, depth + 2))
                stack.append(("joint", f"{name}{f' [{jtype}]' if jtype else ''} ->", depth + 1))
    print(f"chains (--base {tree.root} --tip LEAF; any link on a chain can be --base or --tip):")
    parent: dict[str, tuple[str, bool, str]] = {}
    for link, joints in tree.children.items():
        for name, _, moves, child in joints:
            parent[child] = (name, moves, link)
    for leaf in sorted(link for link, joints in tree.children.items() if not joints):
        path, link = [], leaf
        while link in parent:
            name, moves, link = parent[link]
            if moves:
                path.append(name)
        path.reverse()
        print(f"  {tree.root} -> {leaf}: {len(path)} moving joints"
              + (f" ({', '.join(path)})" if path else ""))


def cmd_export(args: argparse.Namespace) -> int:
    if args.urdf:
        from pathlib import Path

        from generator import read
        from generator.urdf_writer import write_urdf
        chain = read(args.robot, args.base, args.tip)
        path = write_urdf(chain, Path(args.out) / f"{chain.name}.urdf")
        print(f"{chain.name}: wrote {path} (the chain with the same kinematics and dynamics; "
              "gravity and armature are not URDF fields, see docs/formats.md)")
        return 0
    from generator.export import export
    result = export(args.robot, args.out, base=args.base, tip=args.tip, build_out=args.build_out)
    print(f"{result.robot}: wrote {len(result.files)} files to {result.folder}")
    print(f"build it: cmake -S {result.folder} -B {result.folder}/build && "
          f"cmake --build {result.folder}/build")
    return 0


def cmd_mpc(args: argparse.Namespace) -> int:
    import json
    import generator
    from controllers.mpc import MPCOptions, run_mpc
    from controllers.optimal_plots import plot_mpc
    robot = generator.load(args.robot, base=args.base, tip=args.tip)
    options = MPCOptions(horizon=args.horizon, dt=args.dt, provider=args.provider, jit=args.jit,
                         max_iter=args.max_iter, tol=args.tol)
    run = run_mpc(robot, steps=args.steps, options=options, radius=args.radius)
    out = Path(args.out or Path("out") / robot.name / "mpc")
    files = plot_mpc(run, out)
    metrics = run.metrics()
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    print(f"{robot.name}: MPC horizon {args.horizon} x {args.dt * 1000:g} ms, {args.steps} steps, "
          f"provider {run.provider}{' (jit)' if args.jit else ''}")
    print(f"tip error rms {metrics['rms_tip_error_mm']:.3f} mm, max {metrics['max_tip_error_mm']:.3f} mm; "
          f"solve median {metrics['solve_time_median_ms']:.1f} ms, max {metrics['solve_time_max_ms']:.1f} ms; "
          f"met the {args.dt * 1000:g} ms period in {100 * metrics['fraction_met_period']:.0f} % of steps")
    print(f"wrote {out / 'metrics.json'} and {', '.join(f.name for f in files)}")
    return 0


def cmd_trajopt(args: argparse.Namespace) -> int:
    import json
    import generator
    from controllers.optimal_plots import plot_trajopt
    from controllers.trajopt import TrajoptOptions, optimise
    robot = generator.load(args.robot, base=args.base, tip=args.tip)
    options = TrajoptOptions(mode=args.mode, intervals=args.intervals, duration=args.duration,
                             provider=args.provider, jit=args.jit)
    res = optimise(robot, options=options)
    out = Path(args.out or Path("out") / robot.name / f"trajopt_{args.mode}")
    files = plot_trajopt(res, out)
    (out / "metrics.json").write_text(json.dumps(res.metrics(), indent=2) + "\n")
    print(f"{robot.name}: {args.mode} from {res.q_start.round(3).tolist()} to {res.q_goal.round(3).tolist()}: "
          f"T = {res.duration:.3f} s, cost {res.cost:.4g}, {res.iterations} IPOPT iterations, "
          f"{res.solve_time:.2f} s")
    print(f"torques simulated on the plant: final state error {res.final_error:.2e} "
          f"(max joint position error {res.final_position_error:.2e})")
    print(f"wrote {out / 'metrics.json'} and {', '.join(f.name for f in files)}")
    return 0


def _optimal_control_parsers(sub: argparse._SubParsersAction) -> None:
    builds = "folder for the output (default out/<robot>/mpc or out/<robot>/trajopt_<mode>)"
    m = sub.add_parser("mpc", help="track a tip circle with a receding-horizon MPC (CasADi Opti + IPOPT)",
                       description="Multiple shooting on RK4 of the serialized forward dynamics, torque, "
                       "velocity and joint limits from the model, warm-started; run in closed loop on the "
                       "simulated arm. Writes mpc_*.png and metrics.json (tip error [mm], solve time [ms]).")
    _robot_args(m, builds)
    m.add_argument("--horizon", type=HORIZON, default=20, help="horizon steps, 1-1000 (default 20)")
    m.add_argument("--dt", type=STEP_S, default=0.02,
                   help="step and control period [s], at most 1 (default 0.02)")
    m.add_argument("--steps", type=CLOSED_LOOP_STEPS, default=100,
                   help="closed-loop steps, at most 100,000 (default 100)")
    m.add_argument("--radius", type=POSITIVE_FLOAT, default=0.1, help="circle radius [m] (default 0.1)")
    m.add_argument("--provider", choices=("graph", "compiled"), default="graph",
                   help="dynamics: graph (CasADi AD on the serialized graph) or compiled (step_rk4 "
                        "and its Jacobians from the build, where it has them)")
    m.add_argument("--jit", action="store_true", help="compile the NLP with CasADi's code generator and gcc")
    m.add_argument("--max-iter", type=SOLVER_ITERATIONS, default=100, help="IPOPT max_iter (default 100)")
    m.add_argument("--tol", type=TOLERANCE, default=1e-6, help="IPOPT tol, at most 1 (default 1e-6)")
    m.set_defaults(func=cmd_mpc)
    t = sub.add_parser("trajopt", help="optimise a rest-to-rest move (min-torque or min-time) and check it",
                       description="Direct multiple shooting with the same dynamics as mpc; the optimised "
                       "torques are simulated on the plant and the final state error is reported. Writes "
                       "trajopt*.png and metrics.json.")
    _robot_args(t, builds)
    t.add_argument("--mode", choices=("min-torque", "min-time"), default="min-torque",
                   help="objective (default min-torque)")
    t.add_argument("--intervals", type=INTERVALS, default=40,
                   help="shooting intervals, 1-1000 (default 40)")
    t.add_argument("--duration", type=MOVE_S, default=1.0,
                   help="move time [s] (min-torque) or its initial guess (min-time) (default 1)")
    t.add_argument("--provider", choices=("graph", "compiled"), default="graph", help="as for mpc")
    t.add_argument("--jit", action="store_true", help="as for mpc")
    t.set_defaults(func=cmd_trajopt)


def cmd_excite(args: argparse.Namespace) -> int:
    from generator.identify import excitation, identification_model
    from generator.identify_report import write_excitation
    from generator.robots import read
    chain = read(args.robot)
    model = identification_model(chain, friction=not args.no_friction)
    exc = excitation(model, period=args.period, harmonics=args.harmonics, samples=args.samples,
                     acceleration_limit=args.acceleration, iterations=args.iterations, seed=args.seed)
    paths = write_excitation(exc, chain, args.out or f"excitation_{chain.name}")
    for name, lo, hi, v, a, src in zip(chain.joint_names, exc.limits.lower, exc.limits.upper,
                                       exc.limits.velocity, exc.limits.acceleration, exc.limits.sources):
        print(f"  {name}: q in [{lo:.4g}, {hi:.4g}], |qd| <= {v:.4g}, |qdd| <= {a:.4g} ({src})")
    print(f"{chain.name}: {model.base.count} base parameters, condition number "
          f"{exc.condition:.4g} on {len(exc.t)} samples")
    for path in paths:
        print(f"wrote {path}")
    return 0


def cmd_identify(args: argparse.Namespace) -> int:
    from generator.identify_report import identify
    out = args.out or f"identification_{Path(args.data).stem}"
    ident, rep = identify(args.robot, args.data, out, friction=args.friction,
                          weights=None if args.weights == "none" else "auto")
    print(f"{rep['robot']}: {rep['base_parameter_count']} base parameters from {rep['samples']} "
          f"samples, condition number {rep['condition_number']:.4g}")
    for key in ("nominal", "base", "identified"):
        rms = ", ".join(f"{v:.4g}" for v in rep["residual_rms"][key].values())
        print(f"  residual rms {key:<10}: {rms}")
    print(f"wrote {out}/report.md, report.json, figures and {rep['identified_description']}")
    return 0


def parser() -> argparse.ArgumentParser:
    from generator import __version__
    p = argparse.ArgumentParser(prog=PROG, description="Symbolic-to-code robot dynamics generator: "
                                "DH table or URDF -> compiled M, C, G, J, Jdot, fk, dynamics")
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    builds = "folder for builds (default generated/ in a source checkout, else ~/.cache/robot-dyngen)"
    g = sub.add_parser("generate", help="derive, emit and compile the dynamics of a robot",
                       description="Read the description, derive M, C, G, J, Jdot, fk and the "
                       "inverse/forward dynamics with SymPy, emit C, NumPy and CasADi files and "
                       "compile them into OUT/<robot>/. An up-to-date build is reused.")
    _robot_args(g, builds)
    g.add_argument("--force", action="store_true", help="rebuild even if up to date")
    g.set_defaults(func=cmd_generate)
    c = sub.add_parser("check", help="check a robot's generated functions against finite differences",
                       description="Generate (or reuse) the build, then compare its functions at "
                       "random states with finite differences of independently computed "
                       "kinematics and energies, plus structural properties (M symmetric positive "
                       "definite, Mdot - 2C skew). Prints a table; exit status 0 only if all pass.")
    _robot_args(c, builds)
    c.add_argument("--samples", type=whole(1, 100_000), default=20, help="random states (default 20)")
    c.add_argument("--seed", type=seed(), default=0, help="random seed (default 0)")
    c.add_argument("--parameters", action="store_true",
                   help="also check the regressors (generates the parameters group if needed)")
    c.add_argument("--derivatives", action="store_true",
                   help="also check the analytic derivatives and step Jacobians against finite "
                        "differences (generates the derivatives group if needed; minutes for 7 joints)")
    c.set_defaults(func=cmd_check)
    t = sub.add_parser("latex", help="write the derivation as LaTeX (and PDF with pdflatex)",
                       description="Write the derivation of a robot as a LaTeX document "
                       "(derivation.tex, and derivation.pdf where pdflatex is installed).")
    _robot_args(t, "folder for builds: writes DIR/<robot>/derivation.tex (default as for generate)")
    t.add_argument("--symbolic", action="store_true", help="parameters as symbols, not numbers")
    t.add_argument("--base-parameters", action="store_true",
                   help="add a section with the base parameters as regrouped expressions")
    t.set_defaults(func=cmd_latex)
    e = sub.add_parser("export", help="write a self-contained C/CMake project of a robot's dynamics",
                       description="Generate (or reuse) the build, then write into OUT a folder "
                       "that needs no Python: the generated C, a documented header, a C++ Eigen "
                       "header, a CMake project (static and shared library, "
                       "find_package(<robot>_dynamics)), an example program and the licence and "
                       "source of the description.")
    e.add_argument("robot", metavar="ROBOT", help="name in robots/ or path to a .yaml/.urdf file")
    e.add_argument("--out", metavar="DIR", required=True, help="the export folder to write")
    e.add_argument("--base", metavar="LINK", help="base link of a URDF chain")
    e.add_argument("--tip", metavar="LINK", help="tip link of a URDF chain")
    e.add_argument("--build-out", metavar="DIR", help=builds)
    e.add_argument("--urdf", action="store_true",
                   help="write the chain as OUT/<robot>.urdf instead (DH robots too), for "
                        "Pinocchio, MuJoCo or RViz")
    e.set_defaults(func=cmd_export)
    ls = sub.add_parser("list", help="list the robots in robots/, or the links and chains of one file",
                        description="Without an argument: the robots in robots/. With a robot or "
                        "a .urdf, .xacro or MJCF .xml file: its links (bodies) and joints as a tree and the chains from the root "
                        "to every leaf, to choose --base and --tip.")
    ls.add_argument("robot", metavar="ROBOT", nargs="?", help="a robot name or description file")
    ls.add_argument("--xacro", action="store_true",
                    help="expand the file with xacro (also implied by a .xacro suffix); trusted files only")
    ls.add_argument("--package-path", metavar="NAME=DIR", action="append", default=[],
                    help="folder of package NAME for a xacro file's $(find NAME) (repeatable)")
    ls.set_defaults(func=cmd_list)
    x = sub.add_parser("excite", help="design an excitation trajectory for identification",
                       description="Design a periodic finite-Fourier-series trajectory that keeps "
                       "the joint position and velocity limits of the description (defaults where "
                       "it has none: +-pi/2 rad or +-0.2 m, 1 rad/s or 0.5 m/s) and an acceleration "
                       "limit, minimising the condition number of the stacked base regressor. "
                       "Writes excitation.csv, excitation.npz and excitation.png into OUT.")
    x.add_argument("robot", metavar="ROBOT", help="name in robots/ or path to a .yaml/.urdf file")
    x.add_argument("--period", type=POSITIVE_FLOAT, default=10.0, help="period [s] (default 10)")
    x.add_argument("--harmonics", type=whole(1, 1000), default=5, help="harmonics (default 5)")
    x.add_argument("--samples", type=whole(1, 10 ** 7), default=200,
                   help="samples on one period (default 200)")
    x.add_argument("--acceleration", type=POSITIVE_FLOAT, default=None,
                   help="acceleration limit [rad/s^2 or m/s^2] of every joint (default 5)")
    x.add_argument("--iterations", type=whole(0, 100_000), default=300,
                   help="optimisation iterations (default 300)")
    x.add_argument("--seed", type=seed(), default=0, help="random seed (default 0)")
    x.add_argument("--no-friction", action="store_true",
                   help="rigid-body base parameters only (default: with joint friction)")
    x.add_argument("--out", metavar="DIR", help="output folder (default excitation_<robot>)")
    x.set_defaults(func=cmd_excite)
    d = sub.add_parser("identify", help="identify inertial parameters from recorded motion",
                       description="Estimate the base parameters from recorded motion by "
                       "(weighted) least squares, then physically consistent standard parameters "
                       "near the description's whose base projection fits them. DATA: a CSV with "
                       "header t,q1..qn,[qd1..qdn,qdd1..qddn,]tau1..taun (or q_<joint>, ...) or an "
                       "NPZ with t, q, [qd, qdd,] tau; without qd and qdd they come from the periodic "
                       "fit of the excitation when the NPZ carries its period and Fourier "
                       "coefficients a (as excite writes them), else from a Savitzky-Golay filter "
                       "(window 21, degree 4, uniform sampling). Writes "
                       "report.md, report.json, prediction figures and <robot>_identified.yaml "
                       "(a description that generate accepts) into OUT.")
    d.add_argument("robot", metavar="ROBOT", help="name in robots/ or path to a .yaml/.urdf file")
    d.add_argument("--data", metavar="FILE", required=True, help="recorded motion (.csv or .npz)")
    d.add_argument("--friction", action=argparse.BooleanOptionalAction, default=True,
                   help="identify armature and friction per joint too (default: yes)")
    d.add_argument("--weights", choices=("auto", "none"), default="auto",
                   help="auto: per-joint 1/sigma from a first pass (default); none: unweighted")
    d.add_argument("--out", metavar="DIR", help="output folder (default identification_<data>)")
    d.set_defaults(func=cmd_identify)
    from controllers.commands import add_commands   # an error here is a bug: let it show
    add_commands(sub)
    _optimal_control_parsers(sub)
    return p


class _Stderr(logging.Handler):
    """Log records as plain lines on the current sys.stderr (looked up at each record)."""

    def emit(self, record: logging.LogRecord) -> None:
        print(self.format(record), file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default sys.argv[1:]); returns the exit status.

    The library is quiet; here its progress lines (logger "robot_dyngen", level INFO) are shown
    on stderr for every command, including the controller experiments.
    """
    from generator.errors import GeneratorError
    args = parser().parse_args(argv)
    from generator.robots import inertia_check_default, source_options
    from generator.xacro_input import parse_package_path
    log = logging.getLogger("robot_dyngen")
    handler, level = _Stderr(), log.level
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    try:
        packages = dict(parse_package_path(text) for text in getattr(args, "package_path", []))
        with inertia_check_default(getattr(args, "inertia_check", None)), \
                source_options(packages, getattr(args, "xacro", False)):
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
    finally:
        log.removeHandler(handler)
        log.setLevel(level)


def run() -> None:
    """The program's entry point (``robot-dyngen``, ``python cli.py``, ``python -m generator``):
    :func:`main`, then exit with its status. Before exiting, the objects alive are frozen
    (gc.freeze), so that the interpreter's last collections skip the millions a build leaves
    (SymPy's alone add about 0.1 s to a process's exit; after generating sawyer, 0.2 s). Exit
    handlers and file flushes run as ever."""
    code = main()
    import gc
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    run()
