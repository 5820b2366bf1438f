# JR East E233 series commuter car (1067 mm gauge, 20 m car, DT71/TR255 bolsterless air-spring
# bogies), the field-test vehicle of Ishihara, Zhang & Nagumo (Section 3.2) and the DAF study
# (Section 3.3).
#
# Every value: {value, unit, source}. Published E233 masses, inertias and suspension values were not
# found (see /work/shared/DOMAIN.md); dimensions come from JR East / DOMAIN.md, everything else is
# marked "estimate:" with its reasoning. The paper constrains m_B, K_ys and K_zs together with the
# dampers through the roll eigenfrequency 0.451 Hz and its changes (Table 8) and the equivalent
# damping ratios of Table 9 (Eqs. 36-38): that identification belongs to the `multibody:` section
# (owned by the multibody model). The QSA values here are the ones that identification must use:
# body.mass (m_B), suspension.air_spring_lateral_stiffness (K_ys) and
# suspension.air_spring_vertical_stiffness (K_zs).
# Bump stops: no published E233 (or similar narrow-gauge bolsterless commuter bogie) stopper
# clearances or stiffnesses were found (searched: RTRI pages, JRTR "How bogies work", EN 14067-6
# tables); the values below are estimates and `railwind validate` prints how the DAF moves with
# the stops out of reach.
# What they do to the DAF (issue 12, second pass; `railwind validate` rows "DAF split", "DAF
# independent of U0" and the bump-stop sensitivities): at U0 = 20 m/s, 120 km/h the steady
# body-bogie lateral deflection passes the 25 mm clearance, and the stop engaging raises the
# multibody's own overshoot (max D / steady D) from 1.31 to 1.51 at L = 5 m. With both stops out
# of reach in the multibody AND the QSA the model is linear: DAF 1.31 / 1.28 / 0.98 at the issue's
# three points (paper 1.23 / 1.17 / 1.01), the same 1.28-1.31 for U0 = 5-20 m/s as Eq. 35 (no U0)
# says; R^2 of the paper's formula 0.85 on the quick study, 0.79 on the full one (0.53 with the
# stops), max DAF 1.31 / 1.58 at zeta 23.54 / 5.88 % (1.55 / 1.70 with the stops; paper ~1.25 / 1.5).
# The paper's DAF not depending on U0 suggests its stops barely engage, but no E233 stopper data
# was found, so the estimates stay and the sensitivity is shown instead of changing them.
# Third pass (issue 12): the DAF's reference is not the cause. D_static is the QSA of Eq. 13 at
# the full gust (U0 at the vehicle centre, the same yaw and speed), as Eq. 33 says; the
# multibody's own steady state under that wind is within 3 % of it (1.03 x at U0 = 20 m/s with
# the stops engaged, 0.99 at 10 m/s), so taking the multibody's steady D instead would move the
# DAF at (5 m, 20 m/s, 120 km/h) only from 1.55 to 1.51. The U0 dependence is the stops hit in
# the overshoot: mostly the vertical ones (vertical alone out of reach: 1.55 -> 1.33; lateral
# alone: 1.55 -> 1.47). Over the plausible ranges quoted below (lateral 20-30 mm, vertical
# 25-40 mm, stiffness x 0.5 - x 2) the DAF stays 1.51-1.56: with the stops free our car reaches
# 47 mm lateral and 59 mm vertical stop travel at U0 = 20 m/s, 120 km/h (steady 42 / 42 mm), so
# the E233 stops would have to allow more than about 50 mm lateral and 60 mm vertical (or the
# car deflect less: stiffer roll, e.g. an anti-roll bar, or smaller loads than our estimated
# C_S, C_L, C_M) for the paper's U0-independent DAF. Missing sources: DT71/TR255 stopper
# clearances and stiffnesses, air-spring stiffnesses, any anti-roll device, the E233 (RTRI)
# C_S, C_L, C_M; `railwind validate` prints each of these sensitivities.
# Cross-check (tests/physics/test_qsa.py): with these estimates the linearised 2-D model of Fig. 4
# gives f_n = 0.451 Hz for a car-body roll inertia of about 7.0e4 kg m^2 (bisection), and then
# predicts Table 8's cases 2-5 (0.497, 0.411, 0.386, 0.504 Hz vs 0.508, 0.400, 0.377, 0.507 Hz)
# within 3 %. That inertia is 2.5 x a uniform box's (2.85e4 kg m^2), a hint that the stiffness
# estimates are on the high side or m_B on the low side.
name: e233
description: "JR East E233 series commuter EMU car (1067 mm gauge, 20 m car)"

body:
  side_area: {value: 51.1, unit: m^2, source: "estimate: A = L0*H0 as on the 1/10 model of Table 5 (0.513 = 1.95*0.263), with L0 = 19.5 m and H0 = 2.62 m below"}
  height: {value: 2.62, unit: m, source: "estimate: E233 height about 3.62 m above rail (DOMAIN.md, JR East) minus about 1.0 m from rail to the bottom of the body side; the 103-series model has H0 = 2.63 m at full scale (Table 5)"}
  length: {value: 19.5, unit: m, source: "estimate: car 20 m over couplers (DOMAIN.md, JR East); body 19.5 m, the same ratio as the 1/10 model's L0 = 1.95 m (Table 5)"}
  mass: {value: 22000.0, unit: kg, source: "estimate: empty E233 cars weigh roughly 25-35 t in running order (trailer to motor car); minus two bogies of about 5-6.5 t leaves about 20-24 t of car body; 22 t taken. Car-body mass m_B is one of the three values Table 8 scales (m_B, K_ys, K_zs) for f_n = 0.451 Hz"}
  h_gb: {value: 2.07, unit: m, source: "estimate: 103-series full-scale h_GB = 2.14 m (Table 5 x 10) lowered by the floor-height difference (E233 floor 1130 mm per DOMAIN.md vs about 1200 mm on the 103 series)"}
  h1: {value: 1.64, unit: m, source: "estimate: h_GB minus the axle-spring height of about 0.43 m (860 mm wheels, DOMAIN.md; 103-series model 0.214-0.171 = 0.043 m x 10)"}
  h2: {value: 1.18, unit: m, source: "estimate: h_GB minus an air-spring height of about 0.89 m (103-series model 0.214-0.125 = 0.089 m x 10)"}
  h_bc: {value: 2.31, unit: m, source: "estimate: centre of the car-body side area (reference point of F_S and M_R, Eq. B3): bottom of the body side about 1.0 m above rail plus H0/2"}

bogie:
  mass: {value: 6000.0, unit: kg, source: "estimate: bolsterless air-spring bogie with two 860 mm wheelsets (DT71 motor / TR255 trailer), about 5-7 t; 6 t taken"}
  h_gt: {value: 0.55, unit: m, source: "estimate: same as the 103-series bogie, Table 5 h_GT = 0.055 m x 10 (same 860 mm wheel class)"}

track:
  contact_distance: {value: 1.12, unit: m, source: "DOMAIN.md: 1067 mm gauge, contact-point distance about 1.12 m (compare G = 0.112 m on the 1/10 model, Ishihara et al., Table 5)"}

# Per bogie (the 2-D model of Fig. 4 is half a car body on one bogie).
suspension:
  axle_spring_vertical_stiffness_per_side: {value: 2000000.0, unit: N/m, source: "estimate: about 1.0 MN/m per axle box for a narrow-gauge EMU axle-beam bogie, two axle boxes per side per bogie"}
  axle_spring_lateral_half_spacing: {value: 1.0, unit: m, source: "estimate: axle-spring lateral spacing about 2.0 m on a 1067 mm gauge bogie"}
  air_spring_vertical_stiffness: {value: 400000.0, unit: N/m, source: "estimate: about 0.40 MN/m effective per air spring (with auxiliary reservoir), typical of narrow-gauge commuter bolsterless bogies; K_zs of Table 8 / Eq. (37)"}
  air_spring_lateral_stiffness: {value: 180000.0, unit: N/m, source: "estimate: about 0.18 MN/m per air spring (bolsterless bogies take lateral and yaw on the air spring); K_ys of Table 8 / Eq. (36)"}
  air_spring_lateral_half_spacing: {value: 0.95, unit: m, source: "estimate: air-spring lateral spacing about 1.9 m on a 1067 mm gauge bolsterless bogie"}
  lateral_bump_stop_clearance: {value: 25.0, unit: mm, source: "estimate: free lateral play of the secondary lateral stopper, typical 20-30 mm"}
  lateral_bump_stop_stiffness: {value: 2000000.0, unit: N/m, source: "estimate: stopper rubber, about 2 MN/m after contact"}
  vertical_bump_stop_clearance: {value: 30.0, unit: mm, source: "estimate: clearance of the air-spring internal stopper, typical 25-40 mm"}
  vertical_bump_stop_stiffness: {value: 5000000.0, unit: N/m, source: "estimate: rubber stopper inside the air spring, about 5 MN/m after contact"}
  vertical_bump_stop_lateral_half_spacing: {value: 0.95, unit: m, source: "estimate: stoppers inside the air springs (b_vbs = b_ss)"}

# Quasi-static analysis options (Eq. 13 terms).
qsa:
  lateral_vibration_coefficient: {value: 0.05, unit: "1", source: "estimate: F_V = a*(m_B/2)*g*V/Vmax; the printed Eq. (13) lacks the coefficient a (it would give half the body weight at Vmax); 0.05 g is the order of the car-body lateral vibration acceleration allowed for in Japanese static overturning formulas (Kunieda type) - no primary source was available to confirm the exact value, so it is configurable"}
  max_speed: {value: 120.0, unit: km/h, source: "Ishihara et al., Table 7 (highest train velocity of the DAF study)"}

# Reduced 31-DOF multibody model (railwind_ros/physics/mbs; owned by the multibody model, ignored
# by the QSA). Masses, heights, air-spring and axle-spring stiffnesses and bump stops are taken
# from the sections above; this section adds what only the dynamics needs. No published E233
# inertias or primary/contact values were found: each is an "estimate:" with its reasoning, and
# the car-body roll inertia is identified from the paper's eigenfrequency f_n = 0.451 Hz.
multibody:
  body_roll_inertia: {value: 79613.0, unit: kg m^2, source: "identified: roll-mode eigenvalue of the 31-DOF model = 0.451 Hz (Ishihara et al., Table 8 case 1) by brentq on this inertia (`railwind identify --vehicle e233`, re-run after Eqs. 36-37 were read per air spring: the dampers shift the eigenvalue); radius of gyration 1.90 m, 2.8 x a uniform box (see the header: the stiffness estimates are probably high)"}
  body_pitch_inertia: {value: 710000.0, unit: kg m^2, source: "estimate: uniform box m_B (L0^2 + H0^2)/12 = 22 t x (19.5^2 + 2.62^2)/12"}
  body_yaw_inertia: {value: 710000.0, unit: kg m^2, source: "estimate: uniform box m_B (L0^2 + W^2)/12 = 22 t x (19.5^2 + 2.95^2)/12 (width 2.95 m, DOMAIN.md)"}
  wheelset_mass: {value: 1200.0, unit: kg, source: "estimate: 860 mm narrow-gauge wheelset with axle boxes, about 1.1-1.4 t (motor wheelsets heavier); the bogie frame is m_T - 2 m_W"}
  bogie_roll_inertia: {value: 1800.0, unit: kg m^2, source: "estimate: bogie frame (m_T - 2 m_W = 3.6 t) with a radius of gyration of about 0.7 m"}
  bogie_pitch_inertia: {value: 2500.0, unit: kg m^2, source: "estimate: bogie frame 3.6 t, radius of gyration about 0.83 m (2.1 m wheelbase)"}
  bogie_yaw_inertia: {value: 3000.0, unit: kg m^2, source: "estimate: bogie frame 3.6 t, radius of gyration about 0.9 m"}
  wheelset_roll_inertia: {value: 700.0, unit: kg m^2, source: "estimate: 1.2 t wheelset, wheels of about 0.3 t each at +-0.53 m plus the axle and boxes"}
  wheelset_spin_inertia: {value: 80.0, unit: kg m^2, source: "estimate: two 860 mm wheels of about 0.3 t as discs (m r^2 / 2) plus the axle and gear"}
  wheelset_yaw_inertia: {value: 700.0, unit: kg m^2, source: "estimate: equal to the roll inertia (axisymmetric wheelset)"}
  wheel_radius: {value: 0.43, unit: m, source: "DOMAIN.md: DT71/TR255 bogies with 860 mm wheels"}
  lateral_bump_stop_height: {value: 0.80, unit: m, source: "estimate: secondary lateral stopper just below the air-spring seat (air springs at h_GB - h_2 = 0.89 m)"}
  half_bogie_distance: {value: 6.9, unit: m, source: "estimate: bogie centre distance about 13.8 m on a 20 m JR commuter car"}
  half_wheelbase: {value: 1.05, unit: m, source: "DOMAIN.md: 2100 mm bogie wheelbase"}
  primary_longitudinal_stiffness: {value: 5000000.0, unit: N/m, source: "estimate: axle-beam / link axle guidance, about 5 MN/m per axle box longitudinally"}
  primary_lateral_stiffness: {value: 3000000.0, unit: N/m, source: "estimate: about 3 MN/m per axle box laterally"}
  primary_lateral_damping: {value: 0.0, unit: N s/m, source: "estimate: no lateral axle damper"}
  primary_vertical_damping: {value: 15000.0, unit: N s/m, source: "estimate: axle damper of about 15 kN s/m per axle box"}
  secondary_longitudinal_stiffness: {value: 180000.0, unit: N/m, source: "estimate: air-spring shear stiffness, taken equal to the lateral one (bolsterless bogie)"}
  # Eqs. (36)-(37) read per air spring (argued in railwind_ros/physics/mbs/params.py): D_ys and
  # D_zs are ONE damper beside each of the four air springs, 64.9 and 79.8 kN s/m here.
  secondary_lateral_damping_ratio: {value: 25.80, unit: "%", source: "Ishihara et al., Table 9 case 1 (zeta_l); D_ys (per air spring) follows from Eq. (36) with K_ys (per air spring) and m_B above"}
  secondary_vertical_damping_ratio: {value: 21.28, unit: "%", source: "Ishihara et al., Table 9 case 1 (zeta_v); D_zs (per air spring) follows from Eq. (37) with K_zs (per air spring) and m_B above"}
  hertz_coefficient: {value: 9.22e+10, unit: N/m^1.5, source: "estimate: Hertz N = (4/3) E* sqrt(R_eq) delta^1.5 (Johnson, Contact Mechanics, 1985, Sect. 4.2) with E* = 115.4 GPa (steel, nu = 0.3), R_eq = 1/(2 sqrt(AB)) = 0.359 m from the 0.43 m wheel and a 0.30 m rail crown radius (assumed)"}
  conicity: {value: 0.05, unit: "1", source: "estimate: 1/20 conical tread"}
  kalker_f11: {value: 7.06e+6, unit: N, source: "estimate: Kalker linear theory f11 = G c^2 C11, G = 81 GPa, C11 = 4.12 (a/b = 1, nu = 0.25), Hertz contact radius c = 4.6 mm at the nominal wheel load 41.7 kN"}
  kalker_f22: {value: 6.29e+6, unit: N, source: "estimate: Kalker linear theory f22 = G c^2 C22, C22 = 3.67 (a/b = 1, nu = 0.25), same contact as kalker_f11"}
  friction_coefficient: {value: 0.3, unit: "1", source: "estimate: dry steel wheel on rail, about 0.3"}
  flange_clearance: {value: 7.0, unit: mm, source: "estimate: free lateral play of a wheelset between the flanges on 1067 mm gauge, about 7 mm each way"}
  flange_stiffness: {value: 5.0e+7, unit: N/m, source: "estimate: lateral rail/flange contact stiffness, about 50 MN/m"}
  eigen_speed: {value: 60.0, unit: km/h, source: "estimate: mid-range speed of the DAF study (20-120 km/h, Table 7) at which the creep forces are linearised for the eigenvalue analysis"}

# --- multibody_steady: written by `railwind steady-factor --write`; do not edit by hand ---
# The predictor multiplies its ratio by this factor where it is above 1 (never lowering it):
# our multibody's steady state lies above the quasi-static D at low speed (bump stops, flange
# contact) and below it at high speed (the QSA's lateral vibration force F_V).
multibody_steady:
  source: "computed 2026-12-22 by `railwind steady-factor --vehicle e233 --write` (railwind_ros/physics/mbs/steady.py): at each speed the largest steady multibody D over the quasi-static D where the latter is 0.9 or 0.95, over yaws 60, 90, 120 deg and tracks: flat R inf m cant 0 mm; embankment R 600 m cant 85 mm; embankment R -600 m cant 85 mm"
  train_speed: {unit: km/h, values: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80, 85, 90, 95, 100, 105, 110, 115, 120]}
  factor: {unit: "1", values: [1.0547, 1.0522, 1.0461, 1.0399, 1.0335, 1.0271, 1.0206, 1.0139, 1.0072, 1.0004, 0.9934, 0.9864, 0.9793, 0.9721, 0.9648, 0.9574, 0.9522, 0.9477, 0.9433, 0.9390, 0.9347, 0.9306, 0.9265, 0.9225, 0.9187]}
