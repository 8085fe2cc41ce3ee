"""Entry points of the ``dcm-gym`` console script, one module per subcommand.

Each module exposes ``command`` (a typer command function). Heavy imports (torch, pybullet,
matplotlib) happen inside the command so that ``dcm-gym --help`` stays fast.
"""
