"""``python -m baselines`` runs the benchmark (:mod:`baselines.compare`)."""

from baselines.compare import main

raise SystemExit(main())
