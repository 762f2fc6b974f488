"""Command line: argument parsing, config merging and its specs (``stages.resolve``); the work is in ``pipelines`` and ``stages``."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from lit_switch.errors import UserError

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")


GLOBAL_FLAGS = ("anywhere on the line: --verbose shows Lightning's, MLflow's and gymnasium's start-up and INFO "
                "lines; --debug shows the traceback of an error instead of its one-line message")


def split_flags(argv: list[str]) -> tuple[list[str], bool, bool]:
    """(argv without the global flags, verbose, debug): the flags may stand anywhere on the line."""
    return [a for a in argv if a not in ("--verbose", "--debug")], "--verbose" in argv, "--debug" in argv


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lit-switch", description=__doc__, epilog=GLOBAL_FLAGS)
    sub = p.add_subparsers(dest="cmd", required=True)

    cfg = sub.add_parser("config", help="print the resolved config")
    cfg.add_argument("overrides", nargs="*", help="key=value (OmegaConf dotlist)")

    data = sub.add_parser("data", help="generate datasets and summarise them")
    dsub = data.add_subparsers(dest="action", required=True)
    gen = dsub.add_parser("generate", help="generate a dataset: preset=... out=DIR seed=N")
    gen.add_argument("overrides", nargs="*")
    rc = dsub.add_parser("recrop", help="a generated folder's demos with other crop windows: SRC out=DIR data.crop.lead=...")
    rc.add_argument("path", help="a folder written by `lit-switch data generate`")
    rc.add_argument("overrides", nargs="*")
    st = dsub.add_parser("stats", help="summarise a dataset folder, a D4RL hdf5 or a Minari id")
    st.add_argument("path")
    st.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    st.add_argument("--routes", default=None, metavar="PNG", help="draw the route modes' paths to this figure")

    ex = sub.add_parser("expert", help="the scripted expert")
    esub = ex.add_subparsers(dest="action", required=True)
    ev = esub.add_parser("eval", help="success of the 7 subtasks and the canonical chains")
    ev.add_argument("--episodes", type=int, default=50)
    ev.add_argument("--chains", default=None,
                    help="';'-separated chains, e.g. 'microwave,kettle,bottom burner,hinge cabinet;MW-K-LS-SC'; 'none' skips")
    ev.add_argument("--workers", type=int, default=0, help="processes (0 = all cores)")
    ev.add_argument("--seed", type=int, default=1000, help="first episode seed")
    ev.add_argument("--arm-std", type=float, default=None,
                    help="std (rad) of the reset's arm-joint noise; default kitchen.reset.arm_std of configs/kitchen.yaml")
    ev.add_argument("--noise", type=float, default=None,
                    help="std of the expert's arm action noise; default data.play.noise of configs/data.yaml")
    ev.add_argument("--grasp", choices=("visible", "timer"), default=None,
                    help="when the gripper closes (kitchen/expert/style.py); default data.expert.grasp")
    ev.add_argument("--push", choices=("approach", "transit"), default=None,
                    help="where the push plans close the fingers (kitchen/expert/style.py); default data.expert.push")
    ev.add_argument("--json", action="store_true")
    ev.add_argument("overrides", nargs="*", help="key=value, e.g. preset=human (its data.world and noise)")

    pre = sub.add_parser("pretrain", help="train and register the components: key=value overrides")
    pre.add_argument("overrides", nargs="*")

    ft = sub.add_parser("finetune", help="fine-tune on the target demo(s), register, evaluate: task=task1 demos=1 ...")
    ft.add_argument("overrides", nargs="*")
    ft.add_argument("--json", action="store_true", help="print the evaluation as one JSON object, the last line")

    evl = sub.add_parser("evaluate", help="evaluate agents on a target task: task=task1 agents=[gcbc,fist] seeds=20")
    evl.add_argument("overrides", nargs="*")
    evl.add_argument("--json", action="store_true", help="print one JSON object as the last line")

    ui = sub.add_parser("ui", help="the MLflow UI over the project's store on http://127.0.0.1:PORT (Ctrl-C stops it)")
    ui.add_argument("--port", type=int, default=5000)

    pr = sub.add_parser("probe", help="closed-loop probe: each subtask from the demo's own state, per agent: task=task1 trials=10")
    pr.add_argument("overrides", nargs="*")
    pr.add_argument("--json", action="store_true", help="print one JSON object as the last line")

    pa = sub.add_parser("paper", help="the paper's tables and figures from our runs -> docs/results.md (reuses finished jobs)")
    pa.add_argument("overrides", nargs="*")

    mo = sub.add_parser("models", help="the model registry")
    msub = mo.add_subparsers(dest="action", required=True)
    ml = msub.add_parser("list", help="registered versions: aliases, preset, fine-tuned from")
    ml.add_argument("--json", action="store_true")
    mp = msub.add_parser("promote", help="move an alias to a version: models promote gcbc 3 pretrained")
    mp.add_argument("name", help="component (gcbc) or registered name (lit-switch-gcbc)")
    mp.add_argument("version")
    mp.add_argument("alias")
    mpl = msub.add_parser("pull", help="copy a version to a folder (MLflow model + weights-only form)")
    mpl.add_argument("model", help="NAME@ALIAS (gcbc@pretrained) or NAME/VERSION (gcbc/3)")
    mpl.add_argument("--to", required=True, metavar="DIR", help="the folder to write (missing or empty)")
    mpl.add_argument("--json", action="store_true", help="print model.json as the last line")
    return p


def _run(args) -> int:
    if args.cmd == "config":
        from omegaconf import OmegaConf

        from lit_switch.config import load_config

        print(OmegaConf.to_yaml(load_config(args.overrides)))
        return 0
    if args.cmd == "data" and args.action == "generate":
        from lit_switch.config import load_config
        from lit_switch.pipelines.generate import generate

        generate(load_config(args.overrides))
        return 0
    if args.cmd == "data" and args.action == "recrop":
        from lit_switch.config import load_config
        from lit_switch.pipelines.generate import recrop

        recrop(args.path, load_config(args.overrides))
        return 0
    if args.cmd == "data" and args.action == "stats":
        from lit_switch.pipelines.stats import stats

        stats(args.path, as_json=args.json, routes_figure=args.routes)
        return 0
    if args.cmd == "expert" and args.action == "eval":
        from lit_switch.config import load_config
        from lit_switch.pipelines.expert_eval import expert_eval

        cfg = load_config(args.overrides)
        arm_std = float(cfg.kitchen.reset.arm_std) if args.arm_std is None else args.arm_std
        noise = float(cfg.data.play.noise) if args.noise is None else args.noise
        grasp = str(cfg.data.expert.grasp) if args.grasp is None else args.grasp
        push = str(cfg.data.expert.push) if args.push is None else args.push
        expert_eval(episodes=args.episodes, chains=args.chains, workers=args.workers,
                    seed=args.seed, as_json=args.json, arm_std=arm_std, noise=noise, grasp=grasp, push=push,
                    world=str(cfg.data.world), world_version=cfg.data.world_version)
        return 0
    if args.cmd == "pretrain":
        from lit_switch.config import load_config
        from lit_switch.stages.pretrain import pretrain
        from lit_switch.stages.resolve_fits import pretrain_spec

        pretrain(pretrain_spec(load_config(args.overrides)))
        return 0
    if args.cmd == "finetune":
        from lit_switch.config import load_config
        from lit_switch.stages.evaluate import print_result
        from lit_switch.stages.finetune import finetune
        from lit_switch.stages.resolve_fits import finetune_spec

        out = finetune(finetune_spec(load_config(args.overrides)))
        if out["evaluation"] is not None:
            print_result(out["evaluation"], args.json)
        return 0
    if args.cmd == "evaluate":
        from lit_switch.config import load_config
        from lit_switch.pipelines.evaluate import evaluate
        from lit_switch.stages.resolve import evaluate_spec

        evaluate(evaluate_spec(load_config(args.overrides)), as_json=args.json)
        return 0
    if args.cmd == "probe":
        from lit_switch.config import load_config
        from lit_switch.pipelines.probe import probe
        from lit_switch.stages.resolve import probe_spec

        probe(probe_spec(load_config(args.overrides)), as_json=args.json)
        return 0
    if args.cmd == "ui":
        from lit_switch.config import load_config
        from lit_switch.registry.ui import serve

        serve(load_config(), args.port)  # replaces this process; returns only where execv is stubbed (tests)
        return 0
    if args.cmd == "paper":
        from lit_switch.pipelines.paper import paper

        paper(list(args.overrides))
        return 0
    if args.cmd == "models":
        from lit_switch.pipelines import models

        if args.action == "list":
            models.list_models(as_json=args.json)
        elif args.action == "promote":
            models.promote_model(args.name, args.version, args.alias)
        elif args.action == "pull":
            models.pull_model(args.model, args.to, as_json=args.json)
        return 0
    raise UserError(f"unknown command {args.cmd}")


def _fault(e: BaseException) -> int:
    """A non-UserError exception: its fault's one-line fix if known, else type and first line (exit 1)."""
    from lit_switch.faults import fault_message

    msg = fault_message(e)
    if msg is None:
        first = str(e).strip().splitlines()[0] if str(e).strip() else ""
        msg = f"{type(e).__name__}: {first} (rerun with --debug for the traceback)"
    print(f"lit-switch: error: {msg}", file=sys.stderr)
    return 1


def _guarded(args, debug: bool) -> int:
    """``_run(args)`` with SIGINT / SIGTERM unwinding the stack (``lit_switch.signals``) and every error one line."""
    from lit_switch.signals import unwinding

    with unwinding() as caught:
        try:
            return _run(args)
        except UserError as e:
            if debug:
                raise
            print(f"lit-switch: error: {e}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, SystemExit) as e:  # Lightning turns Ctrl-C in a fit into sys.exit(1)
            code = caught.exit_code(e)
            if code is None:
                raise
            print(f"lit-switch: {caught.message()}", file=sys.stderr)
            return code
        except Exception as e:  # a bug or a fault (disk full, store locked): one line unless --debug
            if debug:
                raise
            return _fault(e)


def main(argv: list[str] | None = None) -> int:
    warnings.filterwarnings("ignore")
    argv, verbose, debug = split_flags(list(sys.argv[1:] if argv is None else argv))
    args = _parser().parse_args(argv)
    from lit_switch.terminal import configure

    configure(verbose)
    return _guarded(args, debug)


if __name__ == "__main__":
    sys.exit(main())
