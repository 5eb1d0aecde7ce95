<!--
  A cockroach-scale hexapod for MujocoHexapod.fmu (docs/physics.md): the body and legs of
  models/legs.toml (Periplaneta americana, 0.83 g, Full & Tu 1991) given a third dimension,
  so that the CPG's commands meet a ground that decides contact, friction that lets feet
  slip and a body that can roll, pitch and fall.

  Why this animal and not a robot: LegDynamics.fmu models it, so the physics plant and the
  simple one share every horizontal dimension (hip positions, leg lever, hip sweep, joint
  passive forces, muscle torques and activation time constant), the same CPG timing fits
  both (a 5 Hz tripod is a cockroach's walking-to-running stride) and the two can be put
  side by side in one table. tests/fmi/test_mujoco_model.py checks that the shared values
  equal the entries of models/legs.toml.

  UNITS: SI throughout: lengths m, masses kg, times s, angles rad (compiler angle="radian"),
  joint stiffness N.m/rad, damping N.m.s/rad, actuator gains N.m per unit activation.
  Frame: x forward, y to the left, z up; the body origin is midway between the middle
  legs' hips, at the height of the hips.

  Each leg is one body with two hinges at its hip:
    yaw_<leg>   protraction (+, foot forward) / retraction (-): the one joint of
                LegDynamics, with its limits, stiffness and damping;
    lift_<leg>  levation (+, foot up) / depression (-), about the horizontal axis along
                the body.
  A leg is a femur reaching out sideways (leg_length, 15 mm) and a tibia straight down to
  a spherical foot. Only the feet and the body touch the floor (contype/conaffinity), the
  body only when the hexapod has fallen.

  Actuators: four per leg, first-order activation (dyntype filterexact: d act / dt =
  (ctrl - act) / tau, integrated exactly over a step; tau = activation_time_constant of
  legs.toml, the standard first-order fit to insect muscle, Harischandra et al. 2019) and
  torque = gain * act on one hinge. The FMU drives protract_<leg> and lift_<leg> with the
  flexor command (swing: lift and protract) and retract_<leg> and depress_<leg> with the
  extensor command (stance: lower and retract).

  References
    Full RJ, Tu MS (1991) J Exp Biol 156:215-231, mechanics of a rapid running insect.
    Kram R, Wong B, Full RJ (1997) J Exp Biol 200:1919-1929, three-dimensional kinematics
      and limb kinetic energy of running cockroaches.
    Harischandra N, Clare AJ, Zakotnik J, et al. (2019) PLoS Comput Biol 15:e1007437.
    Dai Z, Gorb SN, Schwarz U (2002) J Exp Biol 205:2479-2488, roughness-dependent
      friction force of the tarsal claw system in the beetle Pachnoda marginata.
    MuJoCo 3.17 documentation, Modeling > Contact (solref, solimp) and Computation.
-->
<mujoco model="mujoco_hexapod">
  <compiler angle="radian" autolimits="true"/>

  <!--
    timestep 0.5 ms: ten steps per contact time constant (solref below) and 30 per muscle
    activation time constant; the FMU's physics_step parameter overrides it (and its
    solver_iterations, solver_tolerance the solver's). implicitfast integrates the joint
    damping implicitly, so the light legs (inertia ~1e-9 kg.m2) stay stable at this step.
  -->
  <option timestep="0.0005" gravity="0 0 -9.81" integrator="implicitfast" cone="pyramidal"
          solver="Newton" iterations="100" tolerance="1e-8"/>

  <default>
    <!--
      Contacts: solref time constant 2 ms, critically damped. MuJoCo's default (20 ms) is for
      bodies of metres; under 1 g it would let a foot sink g * tau^2 ~ 4 mm, the height of the
      hips. At 2 ms it sinks ~0.04 mm (MuJoCo docs: keep tau >= 2 time steps).
      Friction 0.8 (sliding): a tarsus with claws on a rough surface grips with a friction
      coefficient of about 1 (Dai et al. 2002); 0.8 is a reasoned, slightly slippery ground.
    -->
    <geom contype="0" conaffinity="0" solref="0.002 1" solimp="0.9 0.95 0.0001" friction="0.8 0.005 0.0001"/>
    <default class="foot">
      <geom type="sphere" size="0.0005" contype="1" conaffinity="0"/>
    </default>
    <default class="hip">
      <!-- yaw: legs.toml angle_min/angle_max, stiffness, damping, neutral_angle 0 -->
      <joint type="hinge" stiffness="1.5e-5" damping="6.0e-7" solreflimit="0.002 1"/>
      <!--
        lift: the joint that carries the body. Stiffness 4e-4 N.m/rad (1.8 N/m at the foot per
        leg) and damping 1e-5 N.m.s/rad (about critical for the body on a tripod: 2 sqrt(k m L^2)
        with a third of 0.83 g at 15 mm): chosen in short trials of the three gaits for a body
        that neither bounces off its feet nor sinks onto the floor (docs/physics.md). Reasoned
        and tuned values, not measurements.
      -->
      <default class="lift">
        <joint stiffness="4e-4" damping="1e-5"/>
      </default>
    </default>
    <!--
      Muscles: gain (N.m at full activation) set per actuator; dynprm = activation time
      constant 0.015 s (legs.toml activation_time_constant). ctrl in [0, 1] as the commands.
    -->
    <general dyntype="filterexact" dynprm="0.015" gaintype="fixed" biastype="none" ctrlrange="0 1"/>
  </default>

  <worldbody>
    <!-- Floor: a plane (infinite for collisions); the only thing the feet touch. -->
    <geom name="floor" type="plane" size="0 0 0.01" contype="1" conaffinity="1" rgba="0.85 0.85 0.8 1"/>
    <light pos="0 0 0.3" dir="0 0 -1"/>

    <!--
      Body: hips 6 mm above the floor (pos z: 5.98 mm, so that the feet start 0.02 mm into the
      floor, about what they sink under the body's weight, and stand on it from t = 0), the
      body 12 mm wide and 5 mm deep, so 3.5 mm
      clear of the floor when standing; a walking cockroach carries its body a few mm up
      (Kram et al. 1997; reasoned to the nearest mm). Length 38 mm (35-40 mm, Full & Tu 1991).
      Mass: the 0.83 g animal of Full & Tu 1991 minus six legs of 20 mg (legs.toml inertia's
      source): 0.71 g, on the axis between the middle legs (legs.toml com_x = 0).
    -->
    <body name="torso" pos="0 0 0.00598">
      <freejoint name="root"/>
      <geom name="torso" type="ellipsoid" size="0.019 0.006 0.0025" mass="0.00071" contype="1" conaffinity="0"
            rgba="0.45 0.3 0.2 1"/>

      <!--
        Legs: hip at (hip_x_front | hip_x_middle | hip_x_hind, +-hip_y, 0) of legs.toml; femur
        length leg_length = 15 mm sideways; tibia 5.5 mm down to a foot of 0.5 mm radius whose
        bottom is 6 mm below the hip (the floor when standing). Leg mass 20 mg (legs.toml):
        femur 12 mg, tibia 7 mg, foot 1 mg (about the proportions of a cockroach leg's
        segments, reasoned). Joint ranges: yaw +-0.5 rad (legs.toml angle_min, angle_max);
        lift -0.3 .. 0.45 rad: room for a few mm of foot clearance in swing, and a depression
        stop that the stance muscles do not reach under the body's weight.
      -->
      <body name="leg_L1" pos="0.016 0.003 0">
        <joint name="yaw_L1" class="hip" axis="0 0 -1" range="-0.5 0.5"/>
        <joint name="lift_L1" class="lift" axis="1 0 0" range="-0.3 0.45"/>
        <geom name="femur_L1" type="capsule" fromto="0 0 0 0 0.015 0" size="0.0004" mass="1.2e-5"/>
        <geom name="tibia_L1" type="capsule" fromto="0 0.015 0 0 0.015 -0.0055" size="0.0003" mass="7e-6"/>
        <geom name="foot_L1" class="foot" pos="0 0.015 -0.0055" mass="1e-6"/>
      </body>
      <body name="leg_L2" pos="0 0.003 0">
        <joint name="yaw_L2" class="hip" axis="0 0 -1" range="-0.5 0.5"/>
        <joint name="lift_L2" class="lift" axis="1 0 0" range="-0.3 0.45"/>
        <geom name="femur_L2" type="capsule" fromto="0 0 0 0 0.015 0" size="0.0004" mass="1.2e-5"/>
        <geom name="tibia_L2" type="capsule" fromto="0 0.015 0 0 0.015 -0.0055" size="0.0003" mass="7e-6"/>
        <geom name="foot_L2" class="foot" pos="0 0.015 -0.0055" mass="1e-6"/>
      </body>
      <body name="leg_L3" pos="-0.016 0.003 0">
        <joint name="yaw_L3" class="hip" axis="0 0 -1" range="-0.5 0.5"/>
        <joint name="lift_L3" class="lift" axis="1 0 0" range="-0.3 0.45"/>
        <geom name="femur_L3" type="capsule" fromto="0 0 0 0 0.015 0" size="0.0004" mass="1.2e-5"/>
        <geom name="tibia_L3" type="capsule" fromto="0 0.015 0 0 0.015 -0.0055" size="0.0003" mass="7e-6"/>
        <geom name="foot_L3" class="foot" pos="0 0.015 -0.0055" mass="1e-6"/>
      </body>
      <!-- Right legs: mirrored (axes so that + is still forward and up). -->
      <body name="leg_R1" pos="0.016 -0.003 0">
        <joint name="yaw_R1" class="hip" axis="0 0 1" range="-0.5 0.5"/>
        <joint name="lift_R1" class="lift" axis="-1 0 0" range="-0.3 0.45"/>
        <geom name="femur_R1" type="capsule" fromto="0 0 0 0 -0.015 0" size="0.0004" mass="1.2e-5"/>
        <geom name="tibia_R1" type="capsule" fromto="0 -0.015 0 0 -0.015 -0.0055" size="0.0003" mass="7e-6"/>
        <geom name="foot_R1" class="foot" pos="0 -0.015 -0.0055" mass="1e-6"/>
      </body>
      <body name="leg_R2" pos="0 -0.003 0">
        <joint name="yaw_R2" class="hip" axis="0 0 1" range="-0.5 0.5"/>
        <joint name="lift_R2" class="lift" axis="-1 0 0" range="-0.3 0.45"/>
        <geom name="femur_R2" type="capsule" fromto="0 0 0 0 -0.015 0" size="0.0004" mass="1.2e-5"/>
        <geom name="tibia_R2" type="capsule" fromto="0 -0.015 0 0 -0.015 -0.0055" size="0.0003" mass="7e-6"/>
        <geom name="foot_R2" class="foot" pos="0 -0.015 -0.0055" mass="1e-6"/>
      </body>
      <body name="leg_R3" pos="-0.016 -0.003 0">
        <joint name="yaw_R3" class="hip" axis="0 0 1" range="-0.5 0.5"/>
        <joint name="lift_R3" class="lift" axis="-1 0 0" range="-0.3 0.45"/>
        <geom name="femur_R3" type="capsule" fromto="0 0 0 0 -0.015 0" size="0.0004" mass="1.2e-5"/>
        <geom name="tibia_R3" type="capsule" fromto="0 -0.015 0 0 -0.015 -0.0055" size="0.0003" mass="7e-6"/>
        <geom name="foot_R3" class="foot" pos="0 -0.015 -0.0055" mass="1e-6"/>
      </body>
    </body>
  </worldbody>

  <!--
    Gains (N.m at full activation):
      protract/retract 1.2e-5: legs.toml protractor_torque / retractor_torque;
      lift 1e-4: lifts a 20 mg leg (2e-6 N.m about the hip) against the lift stiffness by
        about 0.25 rad (4 mm at the foot) within a 0.1 s swing;
      depress 5e-5: three stance legs (a tripod) carry the 8.1 mN weight at 15 mm with 4.1e-5
        N.m each; 5e-5 holds it with a margin and, with the lift stiffness, sets the standing
        height. Lift and depress were tuned with the lift joint (see there): stronger levators
        or depressors make the body hop off its feet at every change of the swing group.
    Order: per leg protract, retract, lift, depress; legs L1 L2 L3 R1 R2 R3 (the FMU's order).
  -->
  <actuator>
    <general name="protract_L1" joint="yaw_L1" gear="1" gainprm="1.2e-5"/>
    <general name="retract_L1" joint="yaw_L1" gear="-1" gainprm="1.2e-5"/>
    <general name="lift_L1" joint="lift_L1" gear="1" gainprm="1e-4"/>
    <general name="depress_L1" joint="lift_L1" gear="-1" gainprm="5e-5"/>
    <general name="protract_L2" joint="yaw_L2" gear="1" gainprm="1.2e-5"/>
    <general name="retract_L2" joint="yaw_L2" gear="-1" gainprm="1.2e-5"/>
    <general name="lift_L2" joint="lift_L2" gear="1" gainprm="1e-4"/>
    <general name="depress_L2" joint="lift_L2" gear="-1" gainprm="5e-5"/>
    <general name="protract_L3" joint="yaw_L3" gear="1" gainprm="1.2e-5"/>
    <general name="retract_L3" joint="yaw_L3" gear="-1" gainprm="1.2e-5"/>
    <general name="lift_L3" joint="lift_L3" gear="1" gainprm="1e-4"/>
    <general name="depress_L3" joint="lift_L3" gear="-1" gainprm="5e-5"/>
    <general name="protract_R1" joint="yaw_R1" gear="1" gainprm="1.2e-5"/>
    <general name="retract_R1" joint="yaw_R1" gear="-1" gainprm="1.2e-5"/>
    <general name="lift_R1" joint="lift_R1" gear="1" gainprm="1e-4"/>
    <general name="depress_R1" joint="lift_R1" gear="-1" gainprm="5e-5"/>
    <general name="protract_R2" joint="yaw_R2" gear="1" gainprm="1.2e-5"/>
    <general name="retract_R2" joint="yaw_R2" gear="-1" gainprm="1.2e-5"/>
    <general name="lift_R2" joint="lift_R2" gear="1" gainprm="1e-4"/>
    <general name="depress_R2" joint="lift_R2" gear="-1" gainprm="5e-5"/>
    <general name="protract_R3" joint="yaw_R3" gear="1" gainprm="1.2e-5"/>
    <general name="retract_R3" joint="yaw_R3" gear="-1" gainprm="1.2e-5"/>
    <general name="lift_R3" joint="lift_R3" gear="1" gainprm="1e-4"/>
    <general name="depress_R3" joint="lift_R3" gear="-1" gainprm="5e-5"/>
  </actuator>
</mujoco>
