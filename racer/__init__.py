"""racer: cars learn to race on random tile tracks, by evolution or by TD3."""

__version__ = "0.1.0"
