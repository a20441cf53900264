"""``frb train`` and ``frb evaluate``: stable-baselines3 design policies; ``frb benchmark``: baselines
on the benchmark tasks (agents.benchmark_cli). Registered through the "frbenv.commands" entry points
in pyproject.toml."""
from __future__ import annotations

import argparse
import json
from frbenv.cli.common import FidelityAction
from frbenv.infra.jsonout import emit


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def _env_kwargs(text: str | None) -> dict:
    if not text:
        return {}
    try:
        kw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--env-kwargs must be a JSON object: {exc}") from None
    if not isinstance(kw, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {text!r}")
    return kw


#: Help of --trust-file (frb train, frb evaluate).
TRUST_HELP = ("{what} is your own file: let stable-baselines3 unpickle the archive entries frbenv cannot rebuild "
              "from the run's config.json (runs code from the file; without this flag they are refused). "
              "Pickle files (.pkl, .joblib) are never read")


#: Modules of the optional ``[rl]`` extra that training and evaluation need.
RL_MODULES = ("torch", "stable_baselines3", "yaml")


def require_rl(command: str) -> None:
    """Raise a clear error naming ``frbenv[rl]`` when the RL extra is not installed."""
    import importlib.util

    from frbenv.model.errors import FrbError
    missing = []
    for name in RL_MODULES:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    if missing:
        raise FrbError(f"{command} needs the optional RL extra ({', '.join(missing)} not installed): "
                       "pip install 'frbenv[rl]'")


def cmd_train(args) -> int:
    require_rl("frb train")
    from .train import train
    if args.surrogate is not None and args.fidelity != "surrogate":
        raise ValueError("--surrogate is only used with --fidelity surrogate")
    if args.surrogate_grid is not None and (args.fidelity != "surrogate" or args.surrogate is not None):
        raise ValueError("--surrogate-grid is only used with --fidelity surrogate and no --surrogate")
    kw = _env_kwargs(args.env_kwargs)
    if args.design is not None:
        kw["design"] = args.design
    result = train(args.algo, args.env, args.fidelity, timesteps=args.timesteps, seed=args.seed, out=args.out,
                   surrogate=args.surrogate, env_kwargs=kw, hyperparams_path=args.hyperparams,
                   eval_freq=args.eval_freq, n_eval_episodes=args.eval_episodes, init_model=args.init_model,
                   surrogate_grid=args.surrogate_grid, progress=not args.quiet, trust_file=args.trust_file)
    summary = {k: result.config[k] for k in ("algo", "env_id", "fidelity", "seed", "timesteps", "wall_s",
                                             "linear_evaluations", "best_mean_reward")}
    summary.update(model=result.model_path, best_model=result.best_model_path,
                   vecnormalize=result.vecnormalize_path)
    if args.json:
        emit(summary)
    else:
        print(f"trained {result.algo.upper()} on {result.env_id} ({result.fidelity}) for {result.timesteps} steps "
              f"in {result.wall_s:.1f} s; {result.linear_evaluations} linear evaluations")
        print(f"best eval mean reward {result.best_mean_reward:.4g}; model {result.model_path}"
              + (f", best {result.best_model_path}" if result.best_model_path else ""))
    return 0


def cmd_evaluate(args) -> int:
    require_rl("frb evaluate")
    from .evaluate import evaluate
    if args.per_context and not args.json:
        raise ValueError("--per-context adds one row per context to the JSON output: use it with --json")
    rep = evaluate(args.model, args.contexts, fidelity=args.fidelity, context_seed=args.context_seed,
                   grid=args.grid, polish=not args.no_polish, progress=not args.quiet, trust_file=args.trust_file,
                   regret=args.regret)
    if args.json:
        d = rep.as_dict()
        if not args.per_context:
            d.pop("per_context")
        emit(d)
        return 0
    r = rep.regret
    print(f"{rep.algo.upper()} {rep.env_id} (trained {rep.trained_fidelity}, evaluated {rep.fidelity}) on "
          f"{rep.n_contexts} held-out contexts")
    print(f"{rep.regret_fidelity} regret vs the per-context optimum: median {r['median']:.4g} (IQR {r['q1']:.4g}-{r['q3']:.4g}), "
          f"mean {r['mean']:.4g}, max {r['max']:.4g}")
    if rep.best_regret is not None:
        b = rep.best_regret
        print(f"regret of the episode's best design: median {b['median']:.4g}, max {b['max']:.4g}")
    w, rr = rep.reward, rep.random_reward
    print(f"reward: policy {w['mean']:.4g} ± {w['std']:.3g}; random designs {rr['mean']:.4g} ± {rr['std']:.3g}; "
          f"optimum {rep.optimum['mean']:.4g}")
    print(f"{rep.evaluations_per_context:g} evaluations and {rep.policy_wall_s_per_context * 1e3:.1f} ms per context "
          f"(dense optimum: {rep.optimum['evaluations_per_context']:.0f} evaluations, "
          f"{rep.optimum['wall_s_per_context']:.2f} s)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "train", help="train a SAC or PPO design policy (stable-baselines3)",
        description=("Train SAC (default) or PPO on frbenv/ClearanceDesign-v0 (one-shot, contextual) or "
                     "frbenv/ClearanceTuning-v0 (iterative) at the linear, surrogate or steady fidelity, with the "
                     "hyperparameters of agents/hyperparams/<algo>.yml. Writes model.zip, best_model.zip "
                     "(EvalCallback), vecnormalize.npz (when normalised), surrogate.npz (surrogate fidelity), "
                     "evaluations.npz and config.json to --out; none of them is a pickle. Without --surrogate, the surrogate fidelity fits a GP on a coarse map of the "
                     "linear reward first (324 linear evaluations on the default 2-D space)."))
    p.add_argument("--algo", choices=("sac", "ppo"), default="sac", help="algorithm (default sac)")
    p.add_argument("--env", choices=("design", "tuning"), default="design",
                   help="design: ClearanceDesign-v0 (default); tuning: ClearanceTuning-v0")
    p.add_argument("--fidelity", choices=("linear", "surrogate", "steady", "nonlinear"), default="linear",
                   action=FidelityAction,
                   help="reward fidelity: linear (min log dec), surrogate (a GP of it) or steady (the settled "
                        "whirl amplitude of the nonlinear model, one design per thread on the batched vector "
                        "environment; ~1-3 s per design: set --timesteps)")
    p.add_argument("--surrogate", default=None, metavar="MODEL",
                   help="GPSurrogate file (surrogate.GPSurrogate.save) for --fidelity surrogate")
    p.add_argument("--surrogate-grid", type=int, default=None, metavar="N",
                   help="without --surrogate: points per axis of the linear map the GP is fitted on (default 6)")
    p.add_argument("--design", default=None, metavar="DESIGN.toml", help="design file (default: the baseline)")
    p.add_argument("--timesteps", type=_positive_int, default=None, help="environment steps (default: the YAML's)")
    p.add_argument("--seed", type=int, default=0, help="seed of the algorithm and environments (default 0)")
    p.add_argument("--out", default="frb-out/agent", help="run directory")
    p.add_argument("--hyperparams", default=None, metavar="FILE.yml",
                   help="RL-Zoo-style hyperparameter file (default agents/hyperparams/<algo>.yml)")
    p.add_argument("--env-kwargs", default=None, metavar="JSON",
                   help='extra environment arguments, e.g. \'{"design_space": ["inner", "outer", "inner_length"]}\'')
    p.add_argument("--eval-freq", type=_positive_int, default=None, help="EvalCallback period, steps (default: YAML)")
    p.add_argument("--eval-episodes", type=_positive_int, default=None, help="EvalCallback episodes (default: YAML)")
    p.add_argument("--init-model", default=None, metavar="MODEL.zip",
                   help="fine-tune this model (e.g. surrogate-trained) instead of starting fresh: the model.zip "
                        "of a `frb train` run directory (read without unpickling; see --trust-file)")
    p.add_argument("--trust-file", action="store_true", help=TRUST_HELP.format(what="--init-model"))
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_train)

    p = subparsers.add_parser(
        "evaluate", help="regret of a trained policy on held-out contexts",
        description=("One episode per held-out context (drawn by the environment from --context-seed), "
                     "regret = per-context optimum minus the policy's reward, with reward statistics and a "
                     "random-design baseline. Linear regret: dense optimum (grid + L-BFGS-B polish) of the "
                     "linear reward; steady regret (default for policies trained with --fidelity steady): "
                     "the optimum of a grid of the steady nonlinear reward, evaluated in one batch."))
    p.add_argument("model", metavar="MODEL.zip", help="model.zip or best_model.zip of a `frb train` run, or its folder (its final model.zip: "
                        "the EvalCallback's best is chosen on freshly drawn contexts, i.e. on noise)")
    p.add_argument("--contexts", type=_positive_int, default=20, help="held-out contexts (default 20)")
    p.add_argument("--fidelity", choices=("linear", "surrogate", "steady", "nonlinear"), default=None,
                   action=FidelityAction,
                   help="fidelity the policy acts at (default: steady, the steady environment, for a policy "
                        "trained there, else linear)")
    p.add_argument("--regret", choices=("linear", "steady", "nonlinear"), default=None, action=FidelityAction,
                   help="objective of the regret (default: steady for a policy trained with --fidelity "
                        "steady, else linear; nonlinear: the deprecated name of steady)")
    p.add_argument("--grid", type=int, default=None,
                   help="optimum grid points per axis (default: about 441 points in all linear, 21 per axis in "
                        "2-D, 8 in 3-D, 5 in 4-D; about 50 steady, 7, 4, 3; refused beyond 20000 linear or 400 "
                        "steady points per context, with the work it would take)")
    p.add_argument("--no-polish", action="store_true",
                   help="linear dense optimum without the L-BFGS-B polish (the steady optimum is a grid)")
    p.add_argument("--context-seed", type=int, default=123_456, help="seed base of the held-out contexts")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--per-context", action="store_true", help="with --json: one row per context")
    p.add_argument("--trust-file", action="store_true", help=TRUST_HELP.format(what="MODEL.zip"))
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_evaluate)

    from .benchmark_cli import register as register_benchmark
    register_benchmark(subparsers)
