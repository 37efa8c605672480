"""Run-time safety (issue 25, docs/safety.md): speed and separation monitoring as ISO/TS 15066
defines it, as a process of its own.

- ssm.py: the pure computation (protective separation distance, separations, modes, the judge);
- monitor.py: `tessera safety`, the monitor on the bus: agents' poses in, each arm's command out;
- governor.py: an arm's side: the command it obeys, and its own stop when the monitor falls silent;
- pose_stream.py: an agent's side: its safety pose, published at a steady wall-clock rate.
"""
