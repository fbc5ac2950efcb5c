"""The energy-optimal trajectory of each gait: one periodic stride of the whole A1, solved as a
direct-collocation nonlinear programme (CasADi, IPOPT) on the model the simulation uses.

``model``: the A1's rigid-body dynamics as CasADi expressions, from Pinocchio's model of ``robot/a1.urdf``
(and checked against Pinocchio); ``schedule``: each gait's fixed contact sequence; ``problem``: the
collocation programme and its solution; ``energy``: the measures a trajectory is scored by.
docs/trajectory_optimum.md says what is modelled and why.
"""
