# Crazyflie 2.x with motion-capture markers, as flown by Landry et al. (2016).
# Format: docs/vehicle_format.md. Units are in the key names; "speed" is the rotor-speed unit of
# the paper's Table I (thrust = kf * squared_speed newtons), not rad/s.
name: crazyflie
mass_kg: 0.034                     # Table I / section VI: 34 g with markers
gravity_m_per_s2: 9.81
arm_length_m: 0.046                # 92 mm rotor to rotor across the vehicle -> 46 mm arm ("+" mixing)
linear_drag_kg_per_s: 0.0          # the paper's model has no drag
inertia_kg_m2: {xx: 2.3951e-5, yy: 2.3951e-5, zz: 3.2347e-5}   # Table I
rotors:
  kf_newton_per_speed2: 0.005022   # Table I, eq. (1)
  km_newton_metre_per_speed2: 1.8580e-5   # Table I, eq. (2)
  min_squared_speed: 2.8           # idle floor (authors' URDF lower limit); 17 % of hover thrust
  max_squared_speed: 40.87         # full duty at nominal_voltage (authors' URDF upper limit):
                                   # thrust/weight 2.46 at 4.2 V, about 2.1 at a loaded 3.9 V
  time_constant_s: 0.02            # rotor speed lag; 7x16 mm brushed motors measure 15-30 ms
duty_map:                          # eq. (16)
  alpha: 0.05                      # smallest duty that turns a rotor
  beta_speed2: 1.0                 # squared speed the rotor jumps to at duty alpha
  nominal_voltage_v: 4.2           # V_max of eq. (16): voltage at which max_squared_speed holds
battery:                           # 1S 250 mAh LiPo
  full_voltage_v: 4.2
  empty_voltage_v: 3.3
  capacity_mah: 250
  internal_resistance_ohm: 0.1     # cell + connector; about 0.23 V of sag at hover
  max_current_per_motor_a: 1.4     # about 2.3 A total at hover
  initial_charge: 0.9
  measurement_time_constant_s: 0.1 # on-board ADC low-pass
attitude_controller:               # eq. (17), duty fractions; roll/pitch 21 rad/s, yaw 6 rad/s at hover
  rate_hz: 500                     # firmware attitude loop
  kp_roll_pitch_duty_per_rad: 0.45
  kd_roll_pitch_duty_per_rad_s: 0.030
  kp_yaw_duty_per_rad: 0.30
  kd_yaw_duty_per_rad_s: 0.08
