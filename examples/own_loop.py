"""Your own control loop around ddmr.Controller, with your own plant.

Here the "plant" is a simulated unicycle integrated by ddmr.unicycle_rk4; on
a robot it would be your motor drivers and your pose estimate. The script
then checks that its loop computed exactly what ddmr.simulate computes: the
controller is the same core function, so every bit agrees.

    python examples/own_loop.py
"""

import numpy as np

import ddmr

robot = ddmr.Robot.turtlebot3_burger()
law = ddmr.Gains.pole_placement(zeta=0.6, omega_n=2.0)
reference = ddmr.trajectories.figure_eight(period=45.0)
dt, steps = 0.01, 3000
controller = ddmr.Controller(robot, law, reference, dt=dt)

q = np.array([1.1, 0.8, 0.0])  # where the robot starts: x, y (m), heading (rad)
poses, wheels = [], []
for k in range(steps + 1):
    cmd = controller.step(tuple(q), t=k * dt)  # measured pose, time in s
    poses.append(q)
    wheels.append((cmd.wheel.right, cmd.wheel.left))  # send these (rad/s) to the drivers
    # The plant: the body speeds the commanded wheels produce, held for dt.
    v, w = cmd.u
    q = ddmr.unicycle_rk4(q, v, w, dt)

sim = ddmr.simulate(reference, law, robot=robot, q0=(1.1, 0.8, 0.0), duration=steps * dt, dt=dt)
same = np.array_equal(np.array(poses), sim.q) and np.array_equal(np.array(wheels), sim.wheel)
print(f"final position error {np.hypot(*controller.last.e[:2]):.2e} m")
print("bit-identical to ddmr.simulate" if same else "DIFFERS from ddmr.simulate")
raise SystemExit(0 if same else 1)
