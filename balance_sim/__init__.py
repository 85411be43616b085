"""balance-sim: humanoid balance with pushing and sliding hand contacts in MuJoCo."""

__version__ = "0.1.0"
