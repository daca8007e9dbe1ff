"""The pinik command.

``main`` assembles the parser from the subcommands and runs one; each subcommand
is one module here (``solve``, ``track``, ``batch``, ``grasp``, ``reach``,
``design``, ``place``, ``check``, ``bench``, ``info``, ``demo``, ``warmup``) with
``add_parser(sub)`` and ``run(args)``. The modules they share: ``args`` (the
options several subcommands take, and the library keywords they become),
``report`` (one-line errors, exit statuses, JSON, pages), ``inputs`` (the files
of points and poses) and ``task`` (the task of ``design`` and ``place``). A new
subcommand is one module and one line in ``main.COMMANDS``.
"""
