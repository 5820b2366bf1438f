# 1/10 scale model vehicle of the JNR 103 series (Hibino et al. 2013a), as used by
# Ishihara, Zhang & Nagumo, "Numerical study of dynamic response of railway vehicles under tunnel
# exit winds using multibody dynamic simulations" (the seed paper).
#
# Every value: {value, unit, source}. Table 5 values are verbatim. The paper does not give the
# suspension stiffnesses of the model; Section 3.1 says the model follows the similarity laws
# (lengths 1/10, masses 1/1000, spring constants 1/100 of the prototype), so the suspension values
# below are prototype-class estimates scaled by those factors, marked "estimate:".
# The top-level `multibody:` section (if present) belongs to the multibody model, not to the QSA.
name: model-103
description: "1/10 scale model of the JNR 103 series commuter car (Hibino et al. 2013a running test)"
scale: {value: 0.1, unit: "1", source: "Ishihara et al., Section 3.1 (model scale 1/10 of the 103 series)"}

body:
  side_area: {value: 0.513, unit: m^2, source: "Ishihara et al., Table 5 (A)"}
  height: {value: 0.263, unit: m, source: "Ishihara et al., Table 5 (H0)"}
  length: {value: 1.95, unit: m, source: "Ishihara et al., Table 5 (L0)"}
  mass: {value: 14.64, unit: kg, source: "Ishihara et al., Table 5 (m_B)"}
  h_gb: {value: 0.214, unit: m, source: "Ishihara et al., Table 5 (h_GB, height of the car-body centre of gravity above rail)"}
  h1: {value: 0.171, unit: m, source: "Ishihara et al., Table 5 (h_1, car-body centre of gravity to axle spring)"}
  h2: {value: 0.125, unit: m, source: "Ishihara et al., Table 5 (h_2, car-body centre of gravity to air spring)"}
  h_bc: {value: 0.2315, unit: m, source: "estimate: height of the centre of the car-body side area, the reference point of F_S and M_R (Eq. B3 takes F_S at h_c and M_R about it); A = L0*H0 exactly, so the side area is the body rectangle; its bottom is taken 0.10 m above rail (1.0 m at full scale, body skirt of a 1150-1200 mm floor commuter car), centre = 0.10 + H0/2"}

bogie:
  mass: {value: 5.295, unit: kg, source: "Ishihara et al., Table 5 (m_T, bogie including two wheelsets)"}
  h_gt: {value: 0.055, unit: m, source: "Ishihara et al., Table 5 (h_GT)"}

track:
  contact_distance: {value: 0.112, unit: m, source: "Ishihara et al., Table 5 (G)"}

# Per bogie (the 2-D model of Fig. 4 is half a car body on one bogie).
suspension:
  axle_spring_vertical_stiffness_per_side: {value: 20000.0, unit: N/m, source: "estimate: prototype-class 1.0 MN/m per axle box (narrow-gauge EMU coil axle spring), two axle boxes per side per bogie = 2.0 MN/m, scaled by 1/100 (Ishihara et al., Section 3.1 similarity)"}
  axle_spring_lateral_half_spacing: {value: 0.10, unit: m, source: "estimate: prototype axle-spring lateral spacing about 2.0 m on a 1067 mm gauge bogie, half = 1.0 m, scaled by 1/10"}
  air_spring_vertical_stiffness: {value: 4000.0, unit: N/m, source: "estimate: prototype-class 0.40 MN/m per air spring (effective, with auxiliary reservoir), scaled by 1/100"}
  air_spring_lateral_stiffness: {value: 1800.0, unit: N/m, source: "estimate: prototype-class 0.18 MN/m per air spring, scaled by 1/100"}
  air_spring_lateral_half_spacing: {value: 0.095, unit: m, source: "estimate: prototype air-spring lateral spacing about 1.9 m, half = 0.95 m, scaled by 1/10"}
  lateral_bump_stop_clearance: {value: 2.5, unit: mm, source: "estimate: prototype-class 25 mm free lateral play of the secondary lateral stopper, scaled by 1/10"}
  lateral_bump_stop_stiffness: {value: 20000.0, unit: N/m, source: "estimate: prototype-class 2.0 MN/m stopper rubber, scaled by 1/100"}
  vertical_bump_stop_clearance: {value: 1.0, unit: mm, source: "estimate: Appendix A says the on-board measurement equipment pushes the body down and reduces the vertical bump-stop clearance (Fig. A1) but gives no value; taken as 1 mm"}
  vertical_bump_stop_stiffness: {value: 750.0, unit: N/m, source: "Ishihara et al., Appendix A, Table A1 (identified K_zs2)"}
  vertical_bump_stop_lateral_half_spacing: {value: 0.095, unit: m, source: "estimate: bump stops taken at the air-spring positions (b_vbs = b_ss)"}

# Quasi-static analysis options (Eq. 13 terms).
qsa:
  lateral_vibration_coefficient: {value: 0.05, unit: "1", source: "estimate: F_V = a*(m_B/2)*g*V/Vmax; the printed Eq. (13) lacks the coefficient a (it would give half the body weight at Vmax); 0.05 g is the order of the car-body lateral vibration acceleration allowed for in Japanese static overturning formulas (Kunieda type) - no primary source was available to confirm the exact value, so it is configurable"}
  max_speed: {value: 80.0, unit: km/h, source: "Ishihara et al., Fig. 12 (highest train velocity of the model-vehicle series, 10-80 km/h)"}

# Reduced 31-DOF multibody model (railwind_ros/physics/mbs; owned by the multibody model, ignored
# by the QSA). Masses, heights, suspension stiffnesses and bump stops come from the sections above.
# The paper gives no inertias or primary values for the 1/10 model: each is an "estimate:" from a
# prototype-class value scaled by the similarity laws of Section 3.1 (lengths 1/10, masses 1/1000,
# springs 1/100, so inertias 1e-5). The secondary dampers are Appendix A's identified values.
multibody:
  # Not identified like the E233's (from the paper's eigenvalue): Table A1 gives the model's
  # eigenvalue 1.581 Hz at 750 / 94, which our model meets with 0.539 kg m^2 (radius 0.192 m, 1.92 m
  # full scale, the E233's 1.90 m); Appendix A then needs K_zs2 ~ 10,900 N/m and Table 6 moves
  # 3.88 -> 2.97 deg, but the eigenvalue at the re-identified values is 2.27 Hz, not 1.581: our model
  # lacks the paper's 27 % gap between eigenvalue and free-roll frequency, so the two Table A1
  # targets cannot both hold. `railwind validate` (full run) prints this sensitivity line.
  body_roll_inertia: {value: 0.247, unit: kg m^2, source: "estimate: m_B = 14.64 kg (Table 5) with a roll radius of gyration of 0.13 m (1/10 of a 1.3 m prototype value)"}
  body_pitch_inertia: {value: 4.72, unit: kg m^2, source: "estimate: uniform box m_B (L0^2 + H0^2)/12 with Table 5's m_B, L0, H0"}
  body_yaw_inertia: {value: 4.74, unit: kg m^2, source: "estimate: uniform box m_B (L0^2 + W^2)/12, width 0.28 m (103 series 2.8 m, DOMAIN.md, x 1/10)"}
  wheelset_mass: {value: 1.1, unit: kg, source: "estimate: prototype-class 1.1 t wheelset x 1/1000; the bogie frame is m_T - 2 m_W (Table 5 m_T = 5.295 kg)"}
  bogie_roll_inertia: {value: 0.0152, unit: kg m^2, source: "estimate: bogie frame 3.1 kg with a radius of gyration of 0.07 m"}
  bogie_pitch_inertia: {value: 0.0214, unit: kg m^2, source: "estimate: bogie frame 3.1 kg with a radius of gyration of 0.083 m"}
  bogie_yaw_inertia: {value: 0.025, unit: kg m^2, source: "estimate: bogie frame 3.1 kg with a radius of gyration of 0.09 m"}
  wheelset_roll_inertia: {value: 0.007, unit: kg m^2, source: "estimate: prototype-class 700 kg m^2 x 1e-5"}
  wheelset_spin_inertia: {value: 0.0008, unit: kg m^2, source: "estimate: prototype-class 80 kg m^2 x 1e-5"}
  wheelset_yaw_inertia: {value: 0.007, unit: kg m^2, source: "estimate: equal to the roll inertia"}
  wheel_radius: {value: 0.043, unit: m, source: "estimate: 860 mm wheels of the 103 series' TR201 bogie (DOMAIN.md) x 1/10"}
  lateral_bump_stop_height: {value: 0.08, unit: m, source: "estimate: just below the air springs (h_GB - h_2 = 0.089 m, Table 5)"}
  half_bogie_distance: {value: 0.69, unit: m, source: "estimate: prototype bogie centre distance about 13.8 m x 1/10"}
  half_wheelbase: {value: 0.105, unit: m, source: "estimate: 2100 mm wheelbase (TR201, DOMAIN.md) x 1/10"}
  primary_longitudinal_stiffness: {value: 50000.0, unit: N/m, source: "estimate: prototype-class 5 MN/m per axle box x 1/100"}
  primary_lateral_stiffness: {value: 30000.0, unit: N/m, source: "estimate: prototype-class 3 MN/m per axle box x 1/100"}
  primary_lateral_damping: {value: 0.0, unit: N s/m, source: "Ishihara et al., Appendix A: no damper is installed in the scale model"}
  primary_vertical_damping: {value: 0.0, unit: N s/m, source: "Ishihara et al., Appendix A: no damper is installed in the scale model"}
  secondary_longitudinal_stiffness: {value: 1800.0, unit: N/m, source: "estimate: taken equal to the air springs' lateral stiffness"}
  # Eqs. (36)-(37) read per air spring (railwind_ros/physics/mbs/params.py): one lateral and one
  # vertical damper beside each air spring. Appendix A's procedure (`railwind identify --vehicle
  # model-103`, bounded root search from the paper's initial 15000 N/m / 158 N s/m) identifies them
  # in OUR model; the paper's own identified 750 N/m / 94 N s/m belong to its SIMPACK model, whose
  # inertias and damper layout it does not give (in ours they give 2.077 Hz and 18.2 %).
  secondary_lateral_damping: {value: 19.70, unit: N s/m, source: "identified: Ishihara et al. Appendix A procedure (Fig. A2) on our 31-DOF model for the measured 2.014 Hz / 4.00 % (Table A1), `railwind identify --vehicle model-103`; paper's identified value 94 N s/m"}
  secondary_vertical_damping: {value: 19.70, unit: N s/m, source: "identified: as secondary_lateral_damping (D_ys = D_zs, Appendix A); paper's identified value 94 N s/m"}
  vertical_bump_stop_stiffness: {value: 184.8, unit: N/m, source: "identified: Appendix A procedure (Fig. A2) on our 31-DOF model, `railwind identify --vehicle model-103`; the frequency is insensitive to K_zs2 below about 460 N/m (met within 1 % with no stop at all), so this value is the exact root, not a well-determined stiffness; paper's identified value 750 N/m (used by the QSA section above)"}
  hertz_coefficient: {value: 2.92e+10, unit: N/m^1.5, source: "estimate: Hertz N = (4/3) E* sqrt(R_eq) delta^1.5 (Johnson, Contact Mechanics, 1985, Sect. 4.2), E* = 115.4 GPa (steel), R_eq = 0.0359 m from a 0.043 m wheel and a 0.030 m rail crown (assumed)"}
  conicity: {value: 0.05, unit: "1", source: "estimate: 1/20 conical tread"}
  kalker_f11: {value: 1.25e+4, unit: N, source: "estimate: Kalker linear theory f11 = G c^2 C11, G = 81 GPa, C11 = 4.12, Hertz contact radius c = 0.19 mm at the nominal wheel load 30.9 N"}
  kalker_f22: {value: 1.11e+4, unit: N, source: "estimate: Kalker linear theory f22 = G c^2 C22, C22 = 3.67, same contact"}
  friction_coefficient: {value: 0.3, unit: "1", source: "estimate: dry steel wheel on rail"}
  flange_clearance: {value: 0.7, unit: mm, source: "estimate: prototype-class 7 mm x 1/10"}
  flange_stiffness: {value: 5.0e+5, unit: N/m, source: "estimate: prototype-class 50 MN/m x 1/100"}
  eigen_speed: {value: 9.8, unit: km/h, source: "Ishihara et al., Section 3.1 (running test speed)"}
  vertical_bump_stop_clearance: {value: 0.0, unit: mm, source: "estimate: Appendix A / Fig. A1(b): the on-board measurement equipment pushes the car body down onto the vertical bump stops, and Section 3.1 attributes the model's higher roll frequency (0.500 vs 0.451 Hz full scale) to these four extra vertical springs, so the multibody takes them as just touching (zero clearance) at rest; overrides the QSA's 1 mm"}
  irregularity_amplitude: {value: 0.175, unit: N, source: "identified: Appendix A / Fig. A3 procedure (bisection on the Table A2 amplitude 0.168 deg) on our 31-DOF model with the identified dampers above, `railwind identify --vehicle model-103`; paper's identified A_sl = 0.208 N in its model"}
  irregularity_frequency: {value: 1.986, unit: Hz, source: "identified: Appendix A / Fig. A3 procedure (bisection on the Table A2 period 0.503 s), `railwind identify --vehicle model-103`; paper's identified B_sl = 1.976 Hz"}
  irregularity_phase: {value: 3.338, unit: rad, source: "Ishihara et al., Appendix A (identified C_sl of Eq. A1 by matching the measured roll in the last period; the measured series is not available to us, so the paper's value is kept)"}

# --- multibody_steady: written by `railwind steady-factor --write`; do not edit by hand ---
# The predictor multiplies its ratio by this factor where it is above 1 (never lowering it):
# our multibody's steady state lies above the quasi-static D at low speed (bump stops, flange
# contact) and below it at high speed (the QSA's lateral vibration force F_V).
multibody_steady:
  source: "computed 2026-12-22 by `railwind steady-factor --vehicle model-103 --write` (railwind_ros/physics/mbs/steady.py): at each speed the largest steady multibody D over the quasi-static D where the latter is 0.9 or 0.95, over yaws 60, 90, 120 deg and tracks: flat R inf m cant 0 mm"
  train_speed: {unit: km/h, values: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80]}
  factor: {unit: "1", values: [1.0063, 1.0010, 0.9926, 0.9844, 0.9762, 0.9679, 0.9596, 0.9509, 0.9422, 0.9342, 0.9266, 0.9192, 0.9119, 0.9049, 0.8980, 0.8914, 0.8849]}
