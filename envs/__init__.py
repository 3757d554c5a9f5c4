"""privnav's environments, missions and command line.

Importing ``envs`` registers the Gymnasium environments (lazy entry points, so
nothing heavy is imported until one is made):

    import gymnasium as gym
    import envs  # noqa: F401  (or gym.make("envs:privnav/ObjectNav-v0"))
    env = gym.make("privnav/ObjectNav-v0", scene_seed=3)
"""

from gymnasium.envs.registration import register, registry

for _id, _kwargs in (
    ("privnav/ObjectNav-v0", {}),
    ("privnav/ObjectNavContinuous-v0", {"continuous": True}),
):
    if _id not in registry:
        register(id=_id, entry_point="envs.objectnav:ObjectNavEnv", kwargs=_kwargs, max_episode_steps=None)
