# Biomechanical limits of the body regions for power and force limiting (Approach 5, pfl_scaling):
# ISO/TS 15066:2016 Annex A, as reproduced in the open literature:
#   - force_n: maximum permissible quasi-static contact force, Table A.2 (the transient limit is
#     contact.transient_factor x this, Table A.2 note; Behrens, Pliske, Umbreit, Piatek, Walter, Elkmann,
#     "A statistical model to determine biomechanical limits for physically safe interactions with
#     collaborative robots", Frontiers in Robotics and AI 8 (2022) 667818, CC BY, section 2 and Table 1);
#   - pressure_n_cm2: maximum permissible quasi-static pressure, Table A.2, the lowest value among the
#     region's specific locations (e.g. chest: sternum 120, pectoral muscle 170 -> 120);
#   - spring_n_mm: effective spring constant K of the region, Table A.2;
#   - mass_kg: effective mass m_H of the region, Table A.3.
# contact_allowed: false marks the regions where ISO/TS 15066 5.5.5.4 excludes contact (skull, face,
# neck): the robot must be at rest before any contact (the strict SSM rule of Approaches 1-4).
# capsules maps every human capsule of ssm_supervisor.capsules.HUMAN_CAPSULE_NAMES to its regions; the
# most restrictive region of a capsule decides (issue 23: trunk = chest, abdomen, back; upper arm =
# upper arm and elbow; forearm = lower arm and wrist; hand = hands and fingers; head = skull, face, neck).
# The permissible speed of a region (ISO/TS 15066 eq. A.6 and A.7, src/ssm_supervisor/README.md,
# "Approach 5"): v = min(F, p A) / sqrt(mu K), mu = (1/m_H + 1/m_R)^-1.
regions:
  skull_forehead: {contact_allowed: false, force_n: 130.0, pressure_n_cm2: 110.0, spring_n_mm: 150.0, mass_kg: 4.4}
  face:           {contact_allowed: false, force_n: 65.0, pressure_n_cm2: 110.0, spring_n_mm: 75.0, mass_kg: 4.4}
  neck:           {contact_allowed: false, force_n: 150.0, pressure_n_cm2: 140.0, spring_n_mm: 50.0, mass_kg: 1.2}
  back_shoulders: {contact_allowed: true, force_n: 210.0, pressure_n_cm2: 160.0, spring_n_mm: 35.0, mass_kg: 40.0}
  chest:          {contact_allowed: true, force_n: 140.0, pressure_n_cm2: 120.0, spring_n_mm: 25.0, mass_kg: 40.0}
  abdomen:        {contact_allowed: true, force_n: 110.0, pressure_n_cm2: 140.0, spring_n_mm: 10.0, mass_kg: 40.0}
  upper_arm_elbow: {contact_allowed: true, force_n: 150.0, pressure_n_cm2: 190.0, spring_n_mm: 30.0, mass_kg: 3.0}
  lower_arm_wrist: {contact_allowed: true, force_n: 160.0, pressure_n_cm2: 180.0, spring_n_mm: 40.0, mass_kg: 2.0}
  hand_fingers:   {contact_allowed: true, force_n: 140.0, pressure_n_cm2: 190.0, spring_n_mm: 75.0, mass_kg: 0.6}
capsules:
  head: [skull_forehead, face, neck]
  trunk: [chest, abdomen, back_shoulders]
  left_upper_arm: [upper_arm_elbow]
  right_upper_arm: [upper_arm_elbow]
  left_forearm: [lower_arm_wrist]
  right_forearm: [lower_arm_wrist]
  left_hand: [hand_fingers]
  right_hand: [hand_fingers]
