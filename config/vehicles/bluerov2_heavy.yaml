# BlueROV2 Heavy (Blue Robotics; 8 T200 thrusters), from a published identification.
# Format: docs/vehicles.md. SI units, radians; the unit is in each key. Tables list the
# hydrodynamic derivatives as negative numbers (X_udot, X_u, X_u|u| < 0); the file takes the
# magnitudes, with the model's signs (M_A = -diag(X_udot, ...), D = -diag(X_u, ...)).
#
# Sources:
#  [vB] M. von Benzon, F. F. Sorensen, E. Uth, J. Jouffroy, J. Liniger, S. Pedersen, "An
#       Open-Source Benchmark Simulator: Control of a BlueROV2 Underwater Robot", J. Mar. Sci.
#       Eng. 10(12):1898, 2022, doi:10.3390/jmse10121898: Table A1 (the Heavy configuration's
#       parameters, hydrodynamics identified in a test pool), Eq. 18 (T200 thrust against the
#       normalised input), Eq. 19 (the thruster's transfer function). We read the values as
#       they are transcribed in the open reproductions of that simulator (the same numbers in
#       several independent ones); the paper's own PDF was not at hand.
#  [Wu] C.-J. Wu, "6-DoF Modelling and Control of a Remotely Operated Vehicle", Flinders
#       University, 2018: Table 4.2 (thruster positions, from Blue Robotics' Heavy drawings),
#       Tables 5.1-5.3 (mass 11.5 kg, inertia 0.16 kg m^2, added mass 5.5/12.7/14.57/0.12,
#       damping 4.03/6.22/5.18/0.07 and 18.18/21.66/36.99/1.55: the standard 6-thruster
#       BlueROV2 of 2018).
# Where they differ we take [vB] throughout: it identifies the Heavy configuration (8
# thrusters, the extra frame and foam: 13.5 kg against [Wu]'s 11.5 kg for the standard
# vehicle), and its mass, added mass, damping and thruster model come from one set of pool
# tests, so they belong together. [Wu]'s Table 4.2 gives the thruster positions as the
# mirror images that [vB]'s rotation recipe (Table A1: rotations of 0, 5.05, 1.91, pi rad of
# one horizontal and one vertical position) gives to within 1 mm; we write [Wu]'s exact
# mirror values.
name: bluerov2_heavy
description: BlueROV2 Heavy, 8 T200 thrusters; von Benzon et al. 2022 (Table A1)
gravity_mps2: 9.82                       # [vB] Table A1, g

rigid_body:
  mass_kg: 13.5                          # [vB] Table A1, m (Heavy); [Wu] Table 5.1: 11.5 (standard)
  inertia_kgm2: [0.26, 0.23, 0.37]       # [vB] Table A1, I_x, I_y, I_z (principal axes)
  centre_of_gravity_m: [0.0, 0.0, 0.0]   # [vB] Table A1, r_g: the body origin is the CG

hydrostatics:
  centre_of_buoyancy_m: [0.0, 0.0, -0.01]  # [vB] Table A1, r_b: 1 cm above the CG (z down)
  displaced_volume_m3: 0.0134              # [vB] Table A1, V (measured)
  water_density_kgpm3: 1000.0              # [vB] Table A1, rho (the test pool's fresh water)
  # B = rho g V = 131.588 N against W = m g = 132.57 N: 0.98 N heavy in the water, as [vB]

# -X_udot, -Y_vdot, -Z_wdot (kg), -K_pdot, -M_qdot, -N_rdot (kg m^2): [vB] Table A1
added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]

# -X_u, -Y_v, -Z_w (N s/m), -K_p, -M_q, -N_r (N m s/rad): [vB] Table A1 (no couplings given)
linear_damping:
  diagonal: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]

# -X_u|u|, -Y_v|v|, -Z_w|w| (N s^2/m^2), -K_p|p|, -M_q|q|, -N_r|r| (N m s^2/rad^2):
# [vB] Table A1 (no couplings given). One transcription gives M_q|q| as 0.4; the others 0.47.
quadratic_damping:
  diagonal: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]

payload_events: []                       # none identified

controller:
  # Half of M's diagonal (M_RB + M_A = 19.86, 20.62, 32.18 kg, 0.449, 0.365, 0.592 kg m^2),
  # rounded down: a lower bound with room for the model's error (the paper's M_lower is
  # 0.29-0.75 of its M); docs/vehicles.md, 'M_lower and tau_max'.
  M_lower: [9.9, 10.3, 16.0, 0.22, 0.18, 0.29]
  # K_p = 4 1/s (a 0.25 s pose loop), not the law's I/h (20 1/s at h = 0.05 s): the T200s
  # follow their command with a 0.076 s lag (1.5 h), and with I/h, whose pose loop is deadbeat
  # (one sample), the loop with that lag oscillates into the thrust limits and diverges
  # within 7-21 s; 4 1/s keeps it well clear of that (10 1/s diverged once in our runs).
  # docs/vehicles.md, 'Gains for a new vehicle'.
  K_p: [4.0, 4.0, 4.0, 4.0, 4.0, 4.0]

# Positions: [Wu] Table 4.2 (m, from the body origin, FRD). Directions: [vB] Table A1 (the
# horizontal thrusters at 45 deg, (1, -1, 0)/sqrt(2) turned by 0, pi/2, 3 pi/2, pi about z;
# the vertical ones along -z, up). Limits: [vB] Eq. 18 at input +-1, +-30.4 N (the odd
# polynomial -140.3 V^9 + 389.9 V^7 - 404.1 V^5 + 176.0 V^3 + 8.9 V, symmetric). Blue
# Robotics' T200 bollard data at 16 V give more (and ~30% more forward than reverse), but
# not at [vB]'s supply; we keep [vB]'s identified thrust with its identified hydrodynamics.
# Time constant: 0.076 s, the dominant (real) pole, -13.16 1/s, of [vB] Eq. 19,
# 1 / (s^3 + 89 s^2 + 9258 s + 108700) (the other two, -37.9 +- 82.6i 1/s, are faster).
thrusters:
  - {name: T1, position_m: [0.156, 0.111, 0.085], direction: [0.7071067811865476, -0.7071067811865476, 0.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T2, position_m: [0.156, -0.111, 0.085], direction: [0.7071067811865476, 0.7071067811865476, 0.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T3, position_m: [-0.156, 0.111, 0.085], direction: [-0.7071067811865476, -0.7071067811865476, 0.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T4, position_m: [-0.156, -0.111, 0.085], direction: [-0.7071067811865476, 0.7071067811865476, 0.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T5, position_m: [0.120, 0.218, 0.0], direction: [0.0, 0.0, -1.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T6, position_m: [0.120, -0.218, 0.0], direction: [0.0, 0.0, -1.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T7, position_m: [-0.120, 0.218, 0.0], direction: [0.0, 0.0, -1.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
  - {name: T8, position_m: [-0.120, -0.218, 0.0], direction: [0.0, 0.0, -1.0], f_min_N: -30.4, f_max_N: 30.4, time_constant_s: 0.076}
