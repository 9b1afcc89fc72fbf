"""LeaPER: Learning with Planned Episodic Resets (Pinto et al., AAAI-19), reproduced and extended."""

__version__ = "0.1.0"
