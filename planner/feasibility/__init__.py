"""Feasibility: what a plan is and the contract it is held to.

The constraint catalogue, one record per constraint (:mod:`.constraints`),
the verifier (:mod:`.verify`), the trajectory types (:mod:`.trajectory`)
and the :class:`~.result.Result` every planner returns, with ``check``, the
verification at 2 kHz or finer (:mod:`.result`).  It may import
:mod:`planner.files` and :mod:`planner.robot`; nothing that plans.
"""
