"""The trajectory-optimisation anchor: the same group's optimised A1 (Alqaham, Cheng, Gan, RA-L 2024,
DLARlab/EnergyOptimalGaitSelection, ``+AllCosts/COT.m``), its cost sum |u qd| dt / (M g dx) with
M = 12.454 kg: the absolute mechanical work of eq. 3, on ideal actuators, no controller.

Its numbers per gait of this library's names, speed m/s -> COT:

* ``pronk`` (its PF) and ``bound_no_flight`` (its B0): the ``CostValue`` of each solution in its gait
  libraries ``Data/GaitLibrary/PF_GaitLibrary.mat`` and ``B0_GaitLibrary.mat`` (commit 8bc838e), at the
  speeds of its 0.1 m/s grid that are also this study's (B0 ends at 1.9 m/s);
* ``bound`` (its B2, two flights): its nominal library file is not stored in the repository; 0.73 / 0.44 /
  0.40 are its published values, which its libraries with the centre of mass shifted 10 mm forward and
  back (``Data/B2_CoM_Shift/``) bracket: 0.729-0.730, 0.426-0.451 and 0.388-0.412.
"""

ANCHOR_COT: dict[str, dict[float, float]] = {
    "bound": {0.5: 0.73, 1.5: 0.44, 2.5: 0.40},
    "pronk": {0.5: 0.462, 1.0: 0.334, 1.5: 0.353, 2.0: 0.393, 2.5: 0.440, 3.0: 0.499},
    "bound_no_flight": {0.5: 0.464, 1.0: 0.575, 1.5: 0.852},
}
#: the two-flight bound's, the gait of the paper
TRAJECTORY_OPTIMISATION = ANCHOR_COT["bound"]
ANCHOR_MASS = 12.454  # kg, the anchor's model (ours 12.777 kg; a COT is per unit weight already)
