"""Reinforcement learning on ``privnav/ObjectNav-v0`` with Stable-Baselines3 (``privnav
train-agent``, ``privnav eval-agent --agent sb3:DIR``; the ``[rl]`` extra).

An agent config (YAML, e.g. ``assets/agents/curriculum.yaml``) holds:

* ``env``: ``ObjectNavEnv`` keyword arguments (observation mode, ``max_steps``,
  ``max_geodesic``, ``scene_repeat``, ``targets``, ...); the scene selection is the recipe's;
* ``scenes``: ``seeds`` (``"A-B"`` or a list) and optionally ``rooms`` (keep the seeds whose
  scenes have that many rooms): the training scenes;
* ``n_envs``: subprocess workers (spawned; one torch thread each);
* ``ppo``: keyword arguments of ``stable_baselines3.PPO`` (``MultiInputPolicy``);
* ``save_every``: steps between checkpoints (``--resume`` continues from the last).

A run folder holds ``config.yaml`` (the config it was trained with), ``model.zip``,
``checkpoints/``, ``progress.csv`` (SB3's logger: ``rollout/success_rate``,
``rollout/ep_rew_mean``, ``time/total_timesteps``, ...), ``monitor.csv`` (per episode: return
``r``, length ``l``, ``success``) and ``curve.png``. A resumed run keeps each earlier segment's
CSVs as ``progress.<k>.csv`` and ``monitor.<k>.csv``.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np

from sim.scenes.config import DEFAULT_STYLE, UNNAMED_STYLE

ALGOS = ("ppo",)
CONFIG_KEYS = {"env", "scenes", "n_envs", "algo", "ppo", "save_every"}
# chosen by the recipe, not by a config: the scenes come from ``scenes``, the agent's
# observations must be what its policy was built for
RECIPE_ENV_KEYS = {"scene_seed", "scene_seeds", "preset", "preset_seed", "episodes", "render_mode"}
PPO_DEFAULTS = {"n_steps": 256, "batch_size": 128, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.01}


def load_agent_config(path) -> dict:
    """An agent config, checked: unknown keys, env arguments the env refuses, scenes that
    give no seed, PPO arguments PPO does not take all raise ``ValueError``."""
    import inspect

    import yaml

    from envs.objectnav import ObjectNavEnv
    from perception.datasets import parse_seeds
    from sim.scenes import rooms_for_seed

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no agent config at {path}")
    try:
        cfg = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ValueError(f"{path}: not YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(cfg, dict):
        raise ValueError(f"{path}: expected a mapping of {', '.join(sorted(CONFIG_KEYS))}")
    unknown = sorted(set(cfg) - CONFIG_KEYS)
    if unknown:
        raise ValueError(f"{path}: unknown keys {unknown}; known: {sorted(CONFIG_KEYS)}")
    for key in ("env", "ppo"):
        if cfg.get(key) is not None and not isinstance(cfg[key], dict):
            raise ValueError(f"{path}: {key}: expected a mapping of keyword arguments, got {cfg[key]!r}")
    env = dict(cfg.get("env") or {})
    fixed = sorted(set(env) & RECIPE_ENV_KEYS)
    if fixed:
        raise ValueError(f"{path}: env: {fixed} are set by the recipe (use scenes: for the scenes)")
    if env.get("continuous"):  # the policy acts through DiscreteGoal, its actions are 0..3
        raise ValueError(f"{path}: env: continuous: the agents act in the discrete actions only")
    for key in ("depth_size", "targets"):
        if key in env:
            if not isinstance(env[key], list):  # a bare "chair" would be read letter by letter
                raise ValueError(f"{path}: env: {key}: expected a list, got {env[key]!r}")
            env[key] = tuple(env[key])
    scenes = cfg.get("scenes")
    if not isinstance(scenes, dict) or "seeds" not in scenes or set(scenes) - {"seeds", "rooms"}:
        raise ValueError(f"{path}: scenes: give seeds (and optionally rooms)")
    seeds = scenes["seeds"]
    seeds = parse_seeds(str(seeds), "scenes.seeds") if not isinstance(seeds, list) else seeds
    rooms = scenes.get("rooms")
    if rooms is not None:
        rooms = [rooms] if isinstance(rooms, int) and not isinstance(rooms, bool) else rooms
        if not isinstance(rooms, list) or not all(
            isinstance(r, int) and not isinstance(r, bool) for r in rooms
        ):
            raise ValueError(f"{path}: scenes: rooms: expected a room count or a list of them, got {rooms!r}")
        seeds = [s for s in seeds if rooms_for_seed(s) in rooms]
    if not seeds:
        raise ValueError(f"{path}: scenes: no seed with {rooms} rooms")
    n_envs = cfg.get("n_envs", 2)
    if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
        raise ValueError(f"{path}: n_envs must be a positive integer, got {n_envs!r}")
    algo = cfg.get("algo", "ppo")
    if algo not in ALGOS:
        raise ValueError(f"{path}: algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    ppo = {**PPO_DEFAULTS, **(cfg.get("ppo") or {})}
    from stable_baselines3 import PPO

    known = set(inspect.signature(PPO.__init__).parameters) - {"self", "policy", "env", "verbose", "seed"}
    bad = sorted(set(ppo) - known)
    if bad:
        raise ValueError(f"{path}: ppo: unknown arguments {bad}")
    save_every = cfg.get("save_every", 50_000)
    if isinstance(save_every, bool) or not isinstance(save_every, int) or save_every < 1:
        raise ValueError(f"{path}: save_every must be a positive integer, got {save_every!r}")
    try:
        ObjectNavEnv(scene_seeds=seeds, **env).close()  # the env checks its own arguments
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: env: {e}") from None
    return {"env": env, "seeds": seeds, "n_envs": n_envs, "algo": algo, "ppo": ppo, "save_every": save_every}


def agent_env(env_kwargs: dict):
    """The env an SB3 policy acts in: ``ObjectNavEnv(**env_kwargs)`` with ``DiscreteGoal``."""
    from envs.objectnav import ObjectNavEnv
    from envs.wrappers import DiscreteGoal

    return DiscreteGoal(ObjectNavEnv(**env_kwargs))


def _worker_env(env_kwargs: dict, seeds: list[int]):
    from perception.threads import configure_threads

    configure_threads()
    return agent_env({**env_kwargs, "scene_seeds": seeds})


def worker_seeds(seed: int, done: int, n_envs: int) -> list[int]:
    """The seeds of the workers' first resets in a segment that starts ``done`` steps into a
    run of ``seed`` (SB3's ``VecEnv.seed(s)`` gives worker i the seed s + i): each worker, each
    run seed and each resumed segment its own stream of scenes and episodes (a resumed run
    replayed the first segment's episodes otherwise)."""
    return [seed * 1000 + done + i for i in range(n_envs)]


def _checkpoints(out: Path) -> list[tuple[int, Path]]:
    found = []
    for p in (out / "checkpoints").glob("ppo_*_steps.zip"):
        m = re.fullmatch(r"ppo_(\d+)_steps\.zip", p.name)
        if m:
            found.append((int(m.group(1)), p))
    return sorted(found)


def _keep_segment(out: Path, name: str, done: int) -> None:
    """Move ``out/name.csv`` of an earlier segment aside as ``name.<k>.csv``, without what it
    logged after the checkpoint at ``done`` steps (a stopped run trained on past it, and that
    training is not in the resumed policy)."""
    import csv

    path = out / f"{name}.csv"
    if not path.is_file():
        return
    lines = path.read_text().splitlines(keepends=True)
    comments = [line for line in lines if line.startswith("#")]  # monitor.csv's first line
    rows = list(csv.DictReader([line for line in lines if not line.startswith("#")]))
    if name == "progress":
        rows = [r for r in rows if int(float(r["time/total_timesteps"])) <= done]
    else:  # episodes in order, their lengths summed over the workers
        steps = np.cumsum([int(float(r["l"])) for r in rows])
        rows = rows[: int(np.searchsorted(steps, done, side="right"))]
    k = len(list(out.glob(f"{name}.*.csv")))
    with (out / f"{name}.{k}.csv").open("w", newline="") as f:
        f.writelines(comments)
        if rows:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    path.unlink()


def train_agent(
    config_path, steps: int, out, seed: int = 0, resume: bool = False, progress: bool = True
) -> dict:
    """Train PPO for ``steps`` env steps in all (counting those of a resumed run) and write
    the run folder ``out``. Returns a summary: steps, episodes, final rolling success."""
    import yaml
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecMonitor

    from perception.threads import configure_threads

    cfg = load_agent_config(config_path)
    out = Path(out)
    done = 0
    if resume:
        found = _checkpoints(out)
        if not found:
            raise ValueError(f"--resume: no checkpoint in {out / 'checkpoints'}")
        done, last = found[-1]
    elif (out / "model.zip").exists() or _checkpoints(out):
        raise ValueError(f"{out} holds a trained run: give another --out, or --resume")
    configure_threads()
    envs = SubprocVecEnv(
        [functools.partial(_worker_env, cfg["env"], cfg["seeds"]) for _ in range(cfg["n_envs"])],
        start_method="spawn",
    )
    try:
        # the model first: PPO refuses some arguments (batch_size 1) and a resumed run whose
        # config gives other spaces; nothing in the run folder has changed yet
        try:
            if resume:
                model = PPO.load(last, env=envs, device="cpu")
            else:
                model = PPO("MultiInputPolicy", envs, seed=seed, device="cpu", verbose=0, **cfg["ppo"])
        except (AssertionError, ValueError, TypeError) as e:
            raise ValueError(f"{config_path}: PPO refuses this run: {e}") from None
        out.mkdir(parents=True, exist_ok=True)
        # the run's own copy names the scenes' dress, which a config may leave to the default
        raw = yaml.safe_load(Path(config_path).read_text())
        raw["env"] = {**(raw.get("env") or {}), "style": cfg["env"].get("style", DEFAULT_STYLE)}
        (out / "config.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
        if resume:
            for name in ("progress", "monitor"):
                _keep_segment(out, name, done)
        # VecMonitor gives SB3 its episode statistics and writes them to monitor.csv
        monitored = VecMonitor(envs, str(out / "monitor.csv"), info_keywords=("success", "scene_seed"))
        model.set_env(monitored)
        model.set_logger(configure(str(out), ["csv"]))
        # after PPO's own seeding (``PPO(seed=)`` and ``load`` queue the seeds seed + i, the
        # same for every segment): the workers' first resets in ``learn`` use these
        monitored.seed(worker_seeds(seed, done, cfg["n_envs"])[0])
        save = CheckpointCallback(max(1, cfg["save_every"] // cfg["n_envs"]), str(out / "checkpoints"), "ppo")
        model.learn(
            max(0, steps - done),
            callback=[save, _progress_callback()(steps, done, progress)],
            reset_num_timesteps=not resume,
        )
    finally:
        envs.close()
    model.save(out / "model.zip")
    curve = learning_curve(out)
    (out / "run.yaml").write_text(yaml.safe_dump({"steps": steps, "seed": seed, "config": str(config_path)}))
    return {"out": str(out), "steps": int(model.num_timesteps), **curve}


def _progress_callback():
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        """A tqdm bar over env steps (SB3's own bar needs ``rich``, which is not installed)."""

        def __init__(self, total: int, done: int, enabled: bool):
            super().__init__()
            self.total, self.done, self.enabled = total, done, enabled

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.total, initial=self.done, unit="step", desc="train-agent", disable=not self.enabled
            )

        def _on_step(self) -> bool:
            self.bar.n = int(self.num_timesteps)
            self.bar.refresh() if self.n_calls % 50 == 0 else None
            return True

        def _on_training_end(self) -> None:
            self.bar.n = int(self.num_timesteps)
            self.bar.close()

    return Progress


def _read_csvs(out: Path, name: str) -> list[dict]:
    import csv

    rows = []
    parts = sorted(out.glob(f"{name}.*.csv"), key=lambda p: int(p.suffixes[0][1:]))
    for path in [*parts, out / f"{name}.csv"]:
        if not path.is_file():
            continue
        with path.open() as f:
            lines = [line for line in f if not line.startswith("#")]  # monitor.csv's header line
        rows += list(csv.DictReader(lines))
    return rows


def learning_curve(out, window: int = 100) -> dict:
    """Plot ``out/curve.png`` (rolling success rate and return against env steps, from
    ``monitor.csv``) and return the last window's ``success`` and ``return``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    rows = _read_csvs(out, "monitor")
    if not rows:
        raise ValueError(f"{out}: no episode in monitor.csv")
    lengths = np.array([float(r["l"]) for r in rows])
    steps = np.cumsum(lengths)
    success = np.array([float(r["success"]) for r in rows])
    ret = np.array([float(r["r"]) for r in rows])
    w = min(window, len(rows))
    kernel = np.ones(w) / w
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    a1.plot(steps[w - 1 :], np.convolve(success, kernel, "valid"), color="tab:blue")
    a1.set_ylabel(f"success (last {w} episodes)")
    a1.set_ylim(0, 1)
    a1.grid(alpha=0.3)
    a2.plot(steps[w - 1 :], np.convolve(ret, kernel, "valid"), color="tab:orange")
    a2.set_ylabel(f"return (last {w} episodes)")
    a2.set_xlabel("env steps (all workers)")
    a2.grid(alpha=0.3)
    a1.set_title(f"PPO learning curve: {out.name}, training episodes")
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=110)
    plt.close(fig)
    return {"episodes": len(rows), "success": float(success[-w:].mean()), "return": float(ret[-w:].mean())}


class SB3Agent:
    """A policy trained by ``train-agent``, acting through the env its run folder names."""

    def __init__(self, run_dir, deterministic: bool = False, seed: int = 0):
        from stable_baselines3 import PPO

        run_dir = Path(run_dir)
        if not (run_dir / "model.zip").is_file() or not (run_dir / "config.yaml").is_file():
            raise FileNotFoundError(f"{run_dir}: no model.zip and config.yaml of `privnav train-agent`")
        # a run folder from before styles existed trained on classic scenes
        self.env_kwargs = {"style": UNNAMED_STYLE, **load_agent_config(run_dir / "config.yaml")["env"]}
        self.model = PPO.load(run_dir / "model.zip", device="cpu")
        self.model.set_random_seed(seed)
        self.deterministic = deterministic

    def make_env(self, **overrides):
        """The env this policy was trained in, with ``overrides`` (e.g. ``episodes=FILE``,
        ``max_steps``)."""
        return agent_env({**self.env_kwargs, **overrides})

    def reset(self) -> None:
        pass

    def act(self, obs: dict) -> int:
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return int(action)
