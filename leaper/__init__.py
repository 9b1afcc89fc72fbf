"""LeaPER: Learning with Planned Episodic Resets (Pinto et al., AAAI-19), reproduced and extended.

Importing the package registers the gymnasium environments `leaper/Env1-v0`, `leaper/Env2-v0`,
`leaper/Env3-v0` and `leaper/Scene-v0` (a scene file of your own); see `leaper.envs.gym`.
"""

__version__ = "0.1.0"

from leaper.envs.gym import register_envs as _register_envs  # noqa: E402  (after __version__: light, gymnasium only)

_register_envs()
