"""`leaper train`'s job: LeaPER (Algorithm 1) on a rearrangement scene, with every artifact of a run folder.

run folder: `metrics.csv` (one row per evaluation), `train.rrd` (learning curve, rollouts),
`checkpoints/last.pt` (periodic, for resume) and `checkpoints/final.pt`, `policy.pt` (the final
policy alone: actor, normalisers, scene identity; what `leaper eval` needs), `eval.json` (the final
evaluation by `leaper.evaluation.evaluate`, in `leaper eval`'s schema, plus the training's counters
and settings: train_episodes, env_steps, updates, train_wall_s, train_seed, alpha, plan), `policy.onnx`
(the policy with its normalisers), `plan.npz` (the plan whose states were used for resets),
`plan_states.csv` (with alpha > 0: every plan state's success estimate, draw probability and
episodes started there, at every evaluation; the frontier curriculum's view of the plan).
With seeds=[...], each seed's run folder is `seed_<k>/` inside the job's (`train_seeds`).
"""

from __future__ import annotations

import csv
import signal
import sys
from contextlib import contextmanager
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import torch

from leaper.errors import ArtifactError
from leaper.io import atomic_path
from leaper.planning.plan import Plan, plan_for
from leaper.scene import Scene

CHECKPOINTS = "checkpoints"
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """A training stopped by a signal after saving its checkpoint; the CLI exits with 128 + signum."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


def resolve_plan(cfg, scene: Scene) -> Plan:
    """The plan of `reset.plan`, else the planner's (cached) plan for this scene, planner config and seed."""
    return plan_for(scene, cfg.planner, cfg.seed, cfg.cache_dir, cfg.reset.plan or None)


def plan_reset_states(plan: Plan, scene: Scene) -> np.ndarray:
    """The plan's C-states that are valid MuJoCo reset states (contact allowed, no deep overlap)."""
    return plan.states[plan.reset_state_ids(scene)]


class MetricsCSV:
    """metrics.csv, one row per evaluation; rewritten from the checkpoint's history on resume."""

    def __init__(self, path: Path, history: list[dict]):
        self.path, self.fields = path, None
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            if history:
                self.fields = list(history[0])
                w = csv.DictWriter(f, self.fields)
                w.writeheader()
                w.writerows(history)

    def on_metrics(self, row: dict) -> None:
        new = self.fields is None
        self.fields = self.fields or list(row)
        with open(self.path, "a", newline="") as f:
            w = csv.DictWriter(f, self.fields, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow(row)


class PlanStatesCSV:
    """plan_states.csv: the plan-state curriculum at every evaluation, one row per (evaluation, plan state)."""

    FIELDS = ("episodes", "state", "success_estimate", "probability", "started")

    def __init__(self, path: Path, resumed_episodes: int | None):
        self.path = path
        rows = []
        if resumed_episodes is not None and path.is_file():  # keep the rows up to the resumed checkpoint
            with open(path, newline="") as f:
                rows = [r for r in csv.DictReader(f) if int(r["episodes"]) < resumed_episodes]
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, self.FIELDS)
            w.writeheader()
            w.writerows(rows)

    def on_plan_states(self, episodes: int, sampler) -> None:
        p, q = sampler.estimates(), sampler.probabilities()
        with open(self.path, "a", newline="") as f:
            w = csv.writer(f)
            w.writerows([episodes, i, f"{p[i]:.4f}", f"{q[i]:.5f}", int(sampler.started[i])] for i in range(len(p)))


class ProgressBar:
    def __init__(self, total: int, initial: int):
        from tqdm import tqdm

        self.bar = tqdm(total=total, initial=initial, unit="ep", file=sys.stderr, dynamic_ncols=True, desc="train")
        self.success = float("nan")
        self.last = (initial, None)

    def on_metrics(self, row: dict) -> None:
        self.success = row["success_rate"]

    def on_cycle(self, trainer) -> None:
        c = trainer.counters
        self.bar.update(c["episodes"] - self.bar.n)
        rate = c["env_steps"] / max(c["wall_s"], 1e-9)
        self.bar.set_postfix(success=f"{self.success:.2f}", steps_s=f"{rate:.0f}", updates=c["updates"], refresh=False)

    def close(self) -> None:
        self.bar.close()


class SeedJob:
    """One seed's training in its run folder: the trainer with its callbacks (resumed if asked), then its artifacts."""

    def __init__(self, cfg, run_dir: Path, resume_dir: Path | None = None):
        """resume_dir: the folder a resume names (a seeds=[...] run's parent folder); default run_dir."""
        from leaper.envs.rearrangement import RearrangementEnv
        from leaper.learning.reset import ResetDistribution
        from leaper.learning.trainer import Trainer

        self.cfg, self.run_dir = cfg, Path(run_dir)
        self.resume_dir = Path(resume_dir) if resume_dir is not None else self.run_dir
        self.scene = scene = Scene.from_config(cfg.env)
        resume_path = _resume_path(cfg, self.run_dir)
        plan = None
        if cfg.reset.alpha > 0:
            # A resumed run keeps the plan it started with, even if the planner (or its cache) changed since.
            resumed_plan = self.run_dir / "plan.npz" if resume_path is not None and not cfg.reset.plan else None
            plan = Plan.load(resumed_plan) if resumed_plan is not None and resumed_plan.is_file() else resolve_plan(cfg, scene)
            plan.stamp(scene).save(self.run_dir)
        env_seed, eval_seed = (int(s.generate_state(1)[0]) for s in np.random.SeedSequence(cfg.seed).spawn(2))
        self.env = RearrangementEnv(scene, num_envs=cfg.train.num_envs, seed=env_seed)
        self.eval_env = RearrangementEnv(scene, num_envs=min(cfg.train.eval_num_envs, cfg.train.eval_episodes), seed=eval_seed)
        resets = ResetDistribution.from_config(cfg.reset, start=self.env.sample_start,
                                               plan=plan_reset_states(plan, scene) if plan is not None else None)
        meta = {"env": scene.name, "scene_hash": scene.hash, "alpha": cfg.reset.alpha, "config": asdict(cfg)}
        self.trainer = trainer = Trainer(self.env, self.eval_env, resets, cfg.agent, cfg.train, seed=cfg.seed, meta=meta)
        trainer.checkpoint_path = self.run_dir / CHECKPOINTS / "last.pt"
        if resume_path is not None:
            trainer.load(resume_path)
            print(f"leaper train: resumed from {resume_path} at {trainer.counters['episodes']} episodes", file=sys.stderr)
        callbacks = [MetricsCSV(self.run_dir / "metrics.csv", trainer.history)]
        if trainer.plan_sampler is not None:
            callbacks.append(PlanStatesCSV(self.run_dir / "plan_states.csv",
                                           trainer.counters["next_eval"] if resume_path is not None else None))
        self.recording = _recording(cfg, self.run_dir, scene, trainer.history)
        callbacks += [self.recording] if self.recording is not None else []
        trainer.callbacks = callbacks

    def interrupted(self, signum: int) -> None:
        """Save checkpoints/last.pt after a stop signal and say how to continue."""
        self.trainer.save(self.trainer.checkpoint_path)
        if self.recording is not None:
            self.recording.close()
        print(f"leaper train: interrupted ({signal.Signals(signum).name}) at {self.trainer.counters['episodes']} episodes; "
              f"saved {self.trainer.checkpoint_path}; continue with train.resume=true hydra.run.dir={self.resume_dir}",
              file=sys.stderr)

    def finish(self) -> dict:
        """Final checkpoints, the final evaluation (eval.json), policy.pt and policy.onnx; returns eval.json's content."""
        from leaper.control.controllers import PolicyController
        from leaper.evaluation import evaluate as evaluate_controller
        from leaper.io import write_json_atomic
        from leaper.learning.policy import export_onnx, write_policy_file

        cfg, trainer, run_dir = self.cfg, self.trainer, self.run_dir
        # Checkpoints before the final evaluation, whose draws would otherwise shift a resumed run's RNG.
        final = trainer.save(run_dir / CHECKPOINTS / "final.pt")
        trainer.save(trainer.checkpoint_path)
        # The final evaluation is `leaper eval`'s: one evaluator, one eval.json schema. With the same seed
        # and episodes, `leaper eval controller=policy checkpoint=<this run>` gives the same episodes.
        result = evaluate_controller(self.eval_env, PolicyController(final), cfg.train.final_eval_episodes, cfg.train.final_eval_seed)
        summary = {**result.to_json(), "checkpoint": str(final),
                   "train_episodes": trainer.counters["episodes"], "env_steps": trainer.counters["env_steps"],
                   "updates": trainer.counters["updates"], "train_wall_s": trainer.counters["wall_s"], "train_seed": cfg.seed,
                   "alpha": cfg.reset.alpha, "plan": cfg.reset.plan, "plan_sampling": cfg.reset.plan_sampling}
        summary["policy"] = str(write_policy_file(run_dir / "policy.pt", trainer.meta, trainer.agent.checkpoint_state()))
        if cfg.train.export_onnx:
            summary["onnx"] = str(export_onnx(trainer.policy(), run_dir / "policy.onnx"))
        write_json_atomic(run_dir / "eval.json", summary)
        if self.recording is not None:
            self.recording.close()
        self.env.close()
        self.eval_env.close()
        ci = f"[{result.ci90_low:.2f}, {result.ci90_high:.2f}]"
        print(f"leaper train: {self.scene.name} alpha={cfg.reset.alpha:g} seed={cfg.seed}: final success {result.success_rate:.2f} "
              f"(90% CI {ci}, {result.episodes} episodes) after {trainer.counters['episodes']} training episodes, "
              f"{trainer.counters['wall_s']:.0f} s")
        for name in ("metrics.csv", "plan_states.csv", "train.rrd", "eval.json", f"{CHECKPOINTS}/final.pt", "policy.pt",
                     "policy.onnx", "plan.npz"):
            if (run_dir / name).exists():
                print(f"  {run_dir / name}")
        return summary


@contextmanager
def stop_signals():
    """Ctrl-C, and SIGTERM (`kill`, Slurm's preemption and time limit, a launcher shutting down) set
    stop["signal"]: the training finishes its cycle, saves checkpoints/last.pt and exits with 128 + the signal's number."""
    stop = {"signal": None}
    previous = {s: signal.signal(s, lambda signum, _frame: stop.update(signal=signum)) for s in STOP_SIGNALS}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def train(cfg, run_dir: Path) -> dict:
    """Run (or resume) one training job described by a `TrainCommand`; returns eval.json's content
    (with seeds=[...], a summary of every seed's: see `train_seeds`)."""
    torch.set_num_threads(cfg.train.torch_threads)
    if cfg.seeds is not None:
        return train_seeds(cfg, Path(run_dir))
    job = SeedJob(cfg, run_dir)
    signum = _train_until_done_or_stopped(cfg, job.trainer, job.trainer.train)
    if signum is not None:
        job.interrupted(signum)
        raise Interrupted(signum)
    return job.finish()


def _train_until_done_or_stopped(cfg, shown, train_fn) -> int | None:
    """train_fn(episodes, should_stop) under `stop_signals`, with a progress bar on the trainer `shown`
    (cfg.progress); returns the stop signal's number, None when training ran to its end."""
    bar = ProgressBar(cfg.train.episodes, shown.counters["episodes"]) if cfg.progress else None
    shown.callbacks += [bar] if bar is not None else []
    with stop_signals() as stop:
        try:
            train_fn(cfg.train.episodes, should_stop=lambda: stop["signal"] is not None)
        finally:
            if bar is not None:
                bar.close()
    return stop["signal"]


def train_seeds(cfg, run_dir: Path) -> dict:
    """seeds=[...]: one `SeedJob` per seed in run_dir/seed_<k>/ (a complete run folder of its own, with
    the config `seed=<k>` would have: `leaper report` reads them as separate runs), trained side by side
    by `seeds.SeedBatch`. Returns {"seeds": {k: that seed's eval.json content}}."""
    from leaper.cli.common import RunStatus
    from leaper.learning.seeds import GlobalRNG, SeedBatch

    jobs, rngs, statuses = [], [], []
    try:
        for seed in cfg.seeds:
            sub = run_dir / f"seed_{seed}"
            _seed_hydra_files(run_dir, sub, seed)
            statuses.append(RunStatus(sub, "train"))
            job = SeedJob(replace(cfg, seed=seed, seeds=None), sub, resume_dir=run_dir)
            jobs.append(job)
            rngs.append(GlobalRNG())  # the global generators as this seed's own process would have them now
        batch = SeedBatch([j.trainer for j in jobs], rngs, update=cfg.train.seed_update, workers=cfg.train.torch_threads)
        signum = _train_until_done_or_stopped(cfg, jobs[0].trainer, batch.train)  # the bar follows the first seed
        if signum is not None:
            for k, job in enumerate(jobs):
                batch.within(k, job.interrupted, signum)
                statuses[k].finish("interrupted")
            raise Interrupted(signum)
        summaries = {}
        for k, job in enumerate(jobs):
            summaries[job.cfg.seed] = batch.within(k, job.finish)
            statuses[k].finish("completed")
    except BaseException as exc:
        for status in statuses:
            if status.info["status"] == "running":
                status.finish("failed", error=f"{type(exc).__name__}: {exc}")
        raise
    return {"seeds": summaries}


def _seed_hydra_files(run_dir: Path, sub: Path, seed: int) -> None:
    """sub/.hydra/{config,overrides}.yaml, and of each resume sub/.hydra/resume-<k>/: the parent's, as
    `seed=<seed>` alone would have made them (what `leaper report` reads and prints as the command
    line, and what a resume of the seed folder alone starts from); folders already written are kept."""
    from omegaconf import OmegaConf

    from leaper.cli.resume import resume_folders

    parent = run_dir / ".hydra"
    for folder in [parent, *(p for _, p in resume_folders(run_dir))]:
        target = sub / folder.relative_to(run_dir)
        if (target / "config.yaml").is_file() or not (folder / "config.yaml").is_file():
            continue
        target.mkdir(parents=True, exist_ok=True)
        config = OmegaConf.load(folder / "config.yaml")
        config.seed, config.seeds = seed, None
        overrides = list(OmegaConf.load(folder / "overrides.yaml")) if (folder / "overrides.yaml").is_file() else []
        overrides = [o for o in overrides if o.split("=", 1)[0] not in ("seed", "seeds")]
        overrides += [f"seed={seed}"] if folder == parent else []
        with atomic_path(target / "overrides.yaml") as tmp:
            OmegaConf.save(OmegaConf.create(overrides), tmp)
        with atomic_path(target / "config.yaml") as tmp:
            OmegaConf.save(config, tmp)


def _resume_path(cfg, run_dir: Path) -> Path | None:
    from leaper.learning.policy import checkpoint_file

    if cfg.train.resume_from:
        return checkpoint_file(cfg.train.resume_from)
    last = run_dir / CHECKPOINTS / "last.pt"
    if not cfg.train.resume:
        if cfg.train.auto_resume and last.is_file():
            print(f"leaper train: {last} exists (an earlier attempt of this job): resuming; "
                  "train.auto_resume=false starts over", file=sys.stderr)
            return last
        return None
    if not last.is_file():
        raise ArtifactError(f"train.resume=true but {last} does not exist; pass hydra.run.dir=<the run folder to continue>")
    return last


def _recording(cfg, run_dir: Path, scene: Scene, history: list[dict]):
    try:
        from leaper.viz.train_viz import TrainRecording
    except ImportError as exc:
        print(f"leaper train: no train.rrd ({exc})", file=sys.stderr)
        return None
    rec = TrainRecording(run_dir / "train.rrd", scene, recording_id=f"train-{run_dir.resolve()}", serve=cfg.serve)
    rec.replay(history)
    return rec
