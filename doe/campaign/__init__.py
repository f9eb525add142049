"""The campaign of ``doe run``: a plan, one simulation service, and declared steps.

* :mod:`doe.campaign.plan`: a study validated against its model, and its design
  (:func:`~doe.campaign.plan.prepare_design`); nothing is written.
* :mod:`doe.campaign.simulation`: :class:`~doe.campaign.simulation.SimulationService`,
  the only way a step, the limit check or the refinement obtains runs.
* :mod:`doe.campaign.steps`: the :class:`~doe.campaign.steps.Step` type and the
  one loop that decides, from the folder's manifest, which step runs and which
  keeps its files.
* :mod:`doe.campaign.study_steps`: the steps of a study, in order (the verification at fresh
  points is part of the fit step), and the context they share.
* :mod:`doe.campaign.run`: :func:`~doe.campaign.run.run_campaign`.
* :mod:`doe.campaign.fit`, :mod:`doe.campaign.tables`, :mod:`doe.campaign.workspace`:
  what the fit, the tables and the workspace steps call.

Importing this package imports none of its modules (the CLI's start-up stays light).
"""
