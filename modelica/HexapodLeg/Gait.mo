within HexapodLeg;
block Gait "Walk plan of the hexapod: every leg's desired foot position and velocity in its own base frame, a closed-form function of time, for any periodic gait"
  parameter Types.Ratio duty(min = 0, max = 1) = 0.5 "Duty factor: fraction of the gait cycle each foot is on the ground, in (0, 1); 0.5 with the default offsets is the tripod";
  parameter Types.Ratio leg1_offset(min = 0, max = 1) = 0.0 "Phase offset of leg 1 (left_front), in cycles, in [0, 1): its phase is frac(time / cycle_time + offset)";
  parameter Types.Ratio leg2_offset(min = 0, max = 1) = 0.5 "Phase offset of leg 2 (left_middle), in cycles, in [0, 1): its phase is frac(time / cycle_time + offset)";
  parameter Types.Ratio leg3_offset(min = 0, max = 1) = 0.0 "Phase offset of leg 3 (left_rear), in cycles, in [0, 1): its phase is frac(time / cycle_time + offset)";
  parameter Types.Ratio leg4_offset(min = 0, max = 1) = 0.5 "Phase offset of leg 4 (right_front), in cycles, in [0, 1): its phase is frac(time / cycle_time + offset)";
  parameter Types.Ratio leg5_offset(min = 0, max = 1) = 0.0 "Phase offset of leg 5 (right_middle), in cycles, in [0, 1): its phase is frac(time / cycle_time + offset)";
  parameter Types.Ratio leg6_offset(min = 0, max = 1) = 0.5 "Phase offset of leg 6 (right_rear), in cycles, in [0, 1): its phase is frac(time / cycle_time + offset)";
  parameter Types.Time cycle_time(min = 0) = 2.666666666666667 "Gait cycle T (the default: a 40 mm stride at 30 mm/s, T = stride / (speed duty))";
  parameter Types.Ratio cycles(min = 1) = 3.0 "Gait cycles of walking: the walk time is cycles cycle_time; no foot lifts off after it, swings under way land";
  parameter Real speed(final quantity = "Velocity", final unit = "m/s", min = 0) = 0.03 "Body speed over the ground (at full speed, between the start and stop ramps)";
  parameter Types.Angle heading = 0.0 "Direction of travel in the body frame (0 forward, pi/2 to the left)";
  parameter Types.AngularVelocity yaw_rate = 0.0 "Turning rate of the body about the vertical (at full speed)";
  parameter Types.Length step_height = 0.03 "Swing foot lift: peak height of the swing above the ground";
  parameter Types.Length body_height = 0.1 "Height of the body frame above the ground";
  parameter Types.Position shift_x = 0.0 "Body shift held during the walk, x, walking frame (x forward, y left, z up)";
  parameter Types.Position shift_y = 0.0 "Body shift held during the walk, y, walking frame (x forward, y left, z up)";
  parameter Types.Position shift_z = 0.0 "Body shift held during the walk, z, walking frame (x forward, y left, z up)";
  parameter Types.Angle roll = 0.0 "Body roll offset held during the walk (body pose Rot_z(yaw) Rot_y(pitch) Rot_x(roll))";
  parameter Types.Angle pitch = 0.0 "Body pitch offset held during the walk (body pose Rot_z(yaw) Rot_y(pitch) Rot_x(roll))";
  parameter Types.Angle yaw = 0.0 "Body yaw offset held during the walk (body pose Rot_z(yaw) Rot_y(pitch) Rot_x(roll))";
  parameter Types.Time h(min = 0) = 0.001 "Communication step: the velocity outputs are the chord (p(time + h) - p(time)) / h over the coming step; set it to the step the system runs with";
  parameter Types.Position leg1_mount_x = 0.12 "Hip of leg 1 (left_front): x of its base frame origin in the body frame";
  parameter Types.Position leg1_mount_y = 0.065 "Hip of leg 1 (left_front): y of its base frame origin in the body frame";
  parameter Types.Position leg1_mount_z = 0.0 "Hip of leg 1 (left_front): z of its base frame origin in the body frame";
  parameter Types.Angle leg1_mount_yaw = -0.7853981633974483 "Turn of leg 1's base frame about the body z axis";
  parameter Types.Position leg1_neutral_x = 0.19778174593052023 "Neutral stance position of foot 1, x, body frame";
  parameter Types.Position leg1_neutral_y = 0.14278174593052023 "Neutral stance position of foot 1, y, body frame";
  parameter Types.Position leg2_mount_x = 0.0 "Hip of leg 2 (left_middle): x of its base frame origin in the body frame";
  parameter Types.Position leg2_mount_y = 0.095 "Hip of leg 2 (left_middle): y of its base frame origin in the body frame";
  parameter Types.Position leg2_mount_z = 0.0 "Hip of leg 2 (left_middle): z of its base frame origin in the body frame";
  parameter Types.Angle leg2_mount_yaw = 0.0 "Turn of leg 2's base frame about the body z axis";
  parameter Types.Position leg2_neutral_x = 0.0 "Neutral stance position of foot 2, x, body frame";
  parameter Types.Position leg2_neutral_y = 0.20500000000000002 "Neutral stance position of foot 2, y, body frame";
  parameter Types.Position leg3_mount_x = -0.12 "Hip of leg 3 (left_rear): x of its base frame origin in the body frame";
  parameter Types.Position leg3_mount_y = 0.065 "Hip of leg 3 (left_rear): y of its base frame origin in the body frame";
  parameter Types.Position leg3_mount_z = 0.0 "Hip of leg 3 (left_rear): z of its base frame origin in the body frame";
  parameter Types.Angle leg3_mount_yaw = 0.7853981633974483 "Turn of leg 3's base frame about the body z axis";
  parameter Types.Position leg3_neutral_x = -0.19778174593052023 "Neutral stance position of foot 3, x, body frame";
  parameter Types.Position leg3_neutral_y = 0.14278174593052023 "Neutral stance position of foot 3, y, body frame";
  parameter Types.Position leg4_mount_x = 0.12 "Hip of leg 4 (right_front): x of its base frame origin in the body frame";
  parameter Types.Position leg4_mount_y = -0.065 "Hip of leg 4 (right_front): y of its base frame origin in the body frame";
  parameter Types.Position leg4_mount_z = 0.0 "Hip of leg 4 (right_front): z of its base frame origin in the body frame";
  parameter Types.Angle leg4_mount_yaw = -2.356194490192345 "Turn of leg 4's base frame about the body z axis";
  parameter Types.Position leg4_neutral_x = 0.19778174593052023 "Neutral stance position of foot 4, x, body frame";
  parameter Types.Position leg4_neutral_y = -0.14278174593052023 "Neutral stance position of foot 4, y, body frame";
  parameter Types.Position leg5_mount_x = 0.0 "Hip of leg 5 (right_middle): x of its base frame origin in the body frame";
  parameter Types.Position leg5_mount_y = -0.095 "Hip of leg 5 (right_middle): y of its base frame origin in the body frame";
  parameter Types.Position leg5_mount_z = 0.0 "Hip of leg 5 (right_middle): z of its base frame origin in the body frame";
  parameter Types.Angle leg5_mount_yaw = 3.141592653589793 "Turn of leg 5's base frame about the body z axis";
  parameter Types.Position leg5_neutral_x = -1.3471114790620885e-17 "Neutral stance position of foot 5, x, body frame";
  parameter Types.Position leg5_neutral_y = -0.20500000000000002 "Neutral stance position of foot 5, y, body frame";
  parameter Types.Position leg6_mount_x = -0.12 "Hip of leg 6 (right_rear): x of its base frame origin in the body frame";
  parameter Types.Position leg6_mount_y = -0.065 "Hip of leg 6 (right_rear): y of its base frame origin in the body frame";
  parameter Types.Position leg6_mount_z = 0.0 "Hip of leg 6 (right_rear): z of its base frame origin in the body frame";
  parameter Types.Angle leg6_mount_yaw = 2.356194490192345 "Turn of leg 6's base frame about the body z axis";
  parameter Types.Position leg6_neutral_x = -0.19778174593052023 "Neutral stance position of foot 6, x, body frame";
  parameter Types.Position leg6_neutral_y = -0.14278174593052023 "Neutral stance position of foot 6, y, body frame";
  output Types.Position leg1_foot_x_des "Desired position of foot 1 (left_front), x, resolved in leg 1's base frame";
  output Types.Position leg1_foot_y_des "Desired position of foot 1 (left_front), y, resolved in leg 1's base frame";
  output Types.Position leg1_foot_z_des "Desired position of foot 1 (left_front), z, resolved in leg 1's base frame";
  output Real leg1_foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 1 over the coming step, x, leg 1's base frame: (p(time + h) - p(time)) / h";
  output Real leg1_foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 1 over the coming step, y, leg 1's base frame: (p(time + h) - p(time)) / h";
  output Real leg1_foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 1 over the coming step, z, leg 1's base frame: (p(time + h) - p(time)) / h";
  output Types.Position leg2_foot_x_des "Desired position of foot 2 (left_middle), x, resolved in leg 2's base frame";
  output Types.Position leg2_foot_y_des "Desired position of foot 2 (left_middle), y, resolved in leg 2's base frame";
  output Types.Position leg2_foot_z_des "Desired position of foot 2 (left_middle), z, resolved in leg 2's base frame";
  output Real leg2_foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 2 over the coming step, x, leg 2's base frame: (p(time + h) - p(time)) / h";
  output Real leg2_foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 2 over the coming step, y, leg 2's base frame: (p(time + h) - p(time)) / h";
  output Real leg2_foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 2 over the coming step, z, leg 2's base frame: (p(time + h) - p(time)) / h";
  output Types.Position leg3_foot_x_des "Desired position of foot 3 (left_rear), x, resolved in leg 3's base frame";
  output Types.Position leg3_foot_y_des "Desired position of foot 3 (left_rear), y, resolved in leg 3's base frame";
  output Types.Position leg3_foot_z_des "Desired position of foot 3 (left_rear), z, resolved in leg 3's base frame";
  output Real leg3_foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 3 over the coming step, x, leg 3's base frame: (p(time + h) - p(time)) / h";
  output Real leg3_foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 3 over the coming step, y, leg 3's base frame: (p(time + h) - p(time)) / h";
  output Real leg3_foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 3 over the coming step, z, leg 3's base frame: (p(time + h) - p(time)) / h";
  output Types.Position leg4_foot_x_des "Desired position of foot 4 (right_front), x, resolved in leg 4's base frame";
  output Types.Position leg4_foot_y_des "Desired position of foot 4 (right_front), y, resolved in leg 4's base frame";
  output Types.Position leg4_foot_z_des "Desired position of foot 4 (right_front), z, resolved in leg 4's base frame";
  output Real leg4_foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 4 over the coming step, x, leg 4's base frame: (p(time + h) - p(time)) / h";
  output Real leg4_foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 4 over the coming step, y, leg 4's base frame: (p(time + h) - p(time)) / h";
  output Real leg4_foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 4 over the coming step, z, leg 4's base frame: (p(time + h) - p(time)) / h";
  output Types.Position leg5_foot_x_des "Desired position of foot 5 (right_middle), x, resolved in leg 5's base frame";
  output Types.Position leg5_foot_y_des "Desired position of foot 5 (right_middle), y, resolved in leg 5's base frame";
  output Types.Position leg5_foot_z_des "Desired position of foot 5 (right_middle), z, resolved in leg 5's base frame";
  output Real leg5_foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 5 over the coming step, x, leg 5's base frame: (p(time + h) - p(time)) / h";
  output Real leg5_foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 5 over the coming step, y, leg 5's base frame: (p(time + h) - p(time)) / h";
  output Real leg5_foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 5 over the coming step, z, leg 5's base frame: (p(time + h) - p(time)) / h";
  output Types.Position leg6_foot_x_des "Desired position of foot 6 (right_rear), x, resolved in leg 6's base frame";
  output Types.Position leg6_foot_y_des "Desired position of foot 6 (right_rear), y, resolved in leg 6's base frame";
  output Types.Position leg6_foot_z_des "Desired position of foot 6 (right_rear), z, resolved in leg 6's base frame";
  output Real leg6_foot_vx_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 6 over the coming step, x, leg 6's base frame: (p(time + h) - p(time)) / h";
  output Real leg6_foot_vy_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 6 over the coming step, y, leg 6's base frame: (p(time + h) - p(time)) / h";
  output Real leg6_foot_vz_des(final quantity = "Velocity", final unit = "m/s") "Desired velocity of foot 6 over the coming step, z, leg 6's base frame: (p(time + h) - p(time)) / h";
equation
  // Each output calls the plan's closed form (GaitFootTarget) with the parameters themselves:
  // rumoca 0.9.20 freezes derived parameters, so nothing is precomputed from them.
  leg1_foot_x_des = GaitFootTarget(time, 1, leg1_offset, leg1_mount_x, leg1_mount_y, leg1_mount_z, leg1_mount_yaw, leg1_neutral_x, leg1_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg1_foot_vx_des = (GaitFootTarget(time + h, 1, leg1_offset, leg1_mount_x, leg1_mount_y, leg1_mount_z, leg1_mount_yaw, leg1_neutral_x, leg1_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg1_foot_x_des) / h;
  leg1_foot_y_des = GaitFootTarget(time, 2, leg1_offset, leg1_mount_x, leg1_mount_y, leg1_mount_z, leg1_mount_yaw, leg1_neutral_x, leg1_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg1_foot_vy_des = (GaitFootTarget(time + h, 2, leg1_offset, leg1_mount_x, leg1_mount_y, leg1_mount_z, leg1_mount_yaw, leg1_neutral_x, leg1_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg1_foot_y_des) / h;
  leg1_foot_z_des = GaitFootTarget(time, 3, leg1_offset, leg1_mount_x, leg1_mount_y, leg1_mount_z, leg1_mount_yaw, leg1_neutral_x, leg1_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg1_foot_vz_des = (GaitFootTarget(time + h, 3, leg1_offset, leg1_mount_x, leg1_mount_y, leg1_mount_z, leg1_mount_yaw, leg1_neutral_x, leg1_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg1_foot_z_des) / h;
  leg2_foot_x_des = GaitFootTarget(time, 1, leg2_offset, leg2_mount_x, leg2_mount_y, leg2_mount_z, leg2_mount_yaw, leg2_neutral_x, leg2_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg2_foot_vx_des = (GaitFootTarget(time + h, 1, leg2_offset, leg2_mount_x, leg2_mount_y, leg2_mount_z, leg2_mount_yaw, leg2_neutral_x, leg2_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg2_foot_x_des) / h;
  leg2_foot_y_des = GaitFootTarget(time, 2, leg2_offset, leg2_mount_x, leg2_mount_y, leg2_mount_z, leg2_mount_yaw, leg2_neutral_x, leg2_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg2_foot_vy_des = (GaitFootTarget(time + h, 2, leg2_offset, leg2_mount_x, leg2_mount_y, leg2_mount_z, leg2_mount_yaw, leg2_neutral_x, leg2_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg2_foot_y_des) / h;
  leg2_foot_z_des = GaitFootTarget(time, 3, leg2_offset, leg2_mount_x, leg2_mount_y, leg2_mount_z, leg2_mount_yaw, leg2_neutral_x, leg2_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg2_foot_vz_des = (GaitFootTarget(time + h, 3, leg2_offset, leg2_mount_x, leg2_mount_y, leg2_mount_z, leg2_mount_yaw, leg2_neutral_x, leg2_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg2_foot_z_des) / h;
  leg3_foot_x_des = GaitFootTarget(time, 1, leg3_offset, leg3_mount_x, leg3_mount_y, leg3_mount_z, leg3_mount_yaw, leg3_neutral_x, leg3_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg3_foot_vx_des = (GaitFootTarget(time + h, 1, leg3_offset, leg3_mount_x, leg3_mount_y, leg3_mount_z, leg3_mount_yaw, leg3_neutral_x, leg3_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg3_foot_x_des) / h;
  leg3_foot_y_des = GaitFootTarget(time, 2, leg3_offset, leg3_mount_x, leg3_mount_y, leg3_mount_z, leg3_mount_yaw, leg3_neutral_x, leg3_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg3_foot_vy_des = (GaitFootTarget(time + h, 2, leg3_offset, leg3_mount_x, leg3_mount_y, leg3_mount_z, leg3_mount_yaw, leg3_neutral_x, leg3_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg3_foot_y_des) / h;
  leg3_foot_z_des = GaitFootTarget(time, 3, leg3_offset, leg3_mount_x, leg3_mount_y, leg3_mount_z, leg3_mount_yaw, leg3_neutral_x, leg3_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg3_foot_vz_des = (GaitFootTarget(time + h, 3, leg3_offset, leg3_mount_x, leg3_mount_y, leg3_mount_z, leg3_mount_yaw, leg3_neutral_x, leg3_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg3_foot_z_des) / h;
  leg4_foot_x_des = GaitFootTarget(time, 1, leg4_offset, leg4_mount_x, leg4_mount_y, leg4_mount_z, leg4_mount_yaw, leg4_neutral_x, leg4_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg4_foot_vx_des = (GaitFootTarget(time + h, 1, leg4_offset, leg4_mount_x, leg4_mount_y, leg4_mount_z, leg4_mount_yaw, leg4_neutral_x, leg4_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg4_foot_x_des) / h;
  leg4_foot_y_des = GaitFootTarget(time, 2, leg4_offset, leg4_mount_x, leg4_mount_y, leg4_mount_z, leg4_mount_yaw, leg4_neutral_x, leg4_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg4_foot_vy_des = (GaitFootTarget(time + h, 2, leg4_offset, leg4_mount_x, leg4_mount_y, leg4_mount_z, leg4_mount_yaw, leg4_neutral_x, leg4_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg4_foot_y_des) / h;
  leg4_foot_z_des = GaitFootTarget(time, 3, leg4_offset, leg4_mount_x, leg4_mount_y, leg4_mount_z, leg4_mount_yaw, leg4_neutral_x, leg4_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg4_foot_vz_des = (GaitFootTarget(time + h, 3, leg4_offset, leg4_mount_x, leg4_mount_y, leg4_mount_z, leg4_mount_yaw, leg4_neutral_x, leg4_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg4_foot_z_des) / h;
  leg5_foot_x_des = GaitFootTarget(time, 1, leg5_offset, leg5_mount_x, leg5_mount_y, leg5_mount_z, leg5_mount_yaw, leg5_neutral_x, leg5_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg5_foot_vx_des = (GaitFootTarget(time + h, 1, leg5_offset, leg5_mount_x, leg5_mount_y, leg5_mount_z, leg5_mount_yaw, leg5_neutral_x, leg5_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg5_foot_x_des) / h;
  leg5_foot_y_des = GaitFootTarget(time, 2, leg5_offset, leg5_mount_x, leg5_mount_y, leg5_mount_z, leg5_mount_yaw, leg5_neutral_x, leg5_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg5_foot_vy_des = (GaitFootTarget(time + h, 2, leg5_offset, leg5_mount_x, leg5_mount_y, leg5_mount_z, leg5_mount_yaw, leg5_neutral_x, leg5_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg5_foot_y_des) / h;
  leg5_foot_z_des = GaitFootTarget(time, 3, leg5_offset, leg5_mount_x, leg5_mount_y, leg5_mount_z, leg5_mount_yaw, leg5_neutral_x, leg5_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg5_foot_vz_des = (GaitFootTarget(time + h, 3, leg5_offset, leg5_mount_x, leg5_mount_y, leg5_mount_z, leg5_mount_yaw, leg5_neutral_x, leg5_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg5_foot_z_des) / h;
  leg6_foot_x_des = GaitFootTarget(time, 1, leg6_offset, leg6_mount_x, leg6_mount_y, leg6_mount_z, leg6_mount_yaw, leg6_neutral_x, leg6_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg6_foot_vx_des = (GaitFootTarget(time + h, 1, leg6_offset, leg6_mount_x, leg6_mount_y, leg6_mount_z, leg6_mount_yaw, leg6_neutral_x, leg6_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg6_foot_x_des) / h;
  leg6_foot_y_des = GaitFootTarget(time, 2, leg6_offset, leg6_mount_x, leg6_mount_y, leg6_mount_z, leg6_mount_yaw, leg6_neutral_x, leg6_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg6_foot_vy_des = (GaitFootTarget(time + h, 2, leg6_offset, leg6_mount_x, leg6_mount_y, leg6_mount_z, leg6_mount_yaw, leg6_neutral_x, leg6_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg6_foot_y_des) / h;
  leg6_foot_z_des = GaitFootTarget(time, 3, leg6_offset, leg6_mount_x, leg6_mount_y, leg6_mount_z, leg6_mount_yaw, leg6_neutral_x, leg6_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw);
  leg6_foot_vz_des = (GaitFootTarget(time + h, 3, leg6_offset, leg6_mount_x, leg6_mount_y, leg6_mount_z, leg6_mount_yaw, leg6_neutral_x, leg6_neutral_y, duty, cycle_time, cycles, speed, heading, yaw_rate, step_height, body_height, shift_x, shift_y, shift_z, roll, pitch, yaw) - leg6_foot_z_des) / h;
  annotation (
    experiment(StartTime = 0, StopTime = 8, Interval = 0.001),
    Documentation(info = "<html>
<p>The gait generator of the hexapod system (<code>fmus/HexapodTripod.ssp</code>):
the walk plan of <code>cosim.gait.plan_walk</code> as outputs that are pure
functions of time. For each leg <code>i</code> it gives the desired foot
position <code>leg{i}_foot_{x,y,z}_des</code> in that leg's base frame and the
desired velocity over the coming step <code>leg{i}_foot_v{x,y,z}_des =
(p(time + h) - p(time)) / h</code>, the chord the Python master uses, computed
from the closed form at <code>time + h</code> (so <code>h</code> must be the
system's communication step).</p>
<p>A general periodic gait: duty factor <code>duty</code> and a phase offset
per leg (the defaults are the tripod: <code>duty = 0.5</code>, offsets
<code>0, 0.5, 0, 0.5, 0, 0.5</code> for left front, left middle, left rear,
right front, right middle, right rear). The body follows the walking frame
(<code>GaitWalkingFrame</code>: speed along heading and yaw rate, ramped in
and out over half a cycle) raised to <code>body_height</code> and posed by
the shift and roll, pitch, yaw offsets. The legs' mounts and neutral foot
positions are those of the robot file (the defaults: the default hexapod).
Every foot starts at its neutral position; no foot lifts off after
<code>cycles cycle_time</code>, swings under way land (<code>GaitFootTarget</code>).</p>
<p>The outputs call the closed form with the parameters themselves rather
than through derived parameters, which rumoca 0.9.20 would freeze when the
FMU is generated; the interface is scalar, since Ecos reads FMI 3 arrays as 0.</p>
</html>"));
end Gait;
