#!/usr/bin/env python3
"""The MuJoCo side of the physics cross-check (docs/physics.md#cross-check).

Plays a gait table (the JSON of `spider-gait generate --format json`) on the
URDF of `spider-ik urdf` in MuJoCo, with the servo model of spider-kit's
`spider-run physics`, and prints per cycle the advance against the stride,
the drift and the tilt, and per swing whether the foot touched the floor
during its carry, as JSON on stdout.

The servo model is spider-kit's, applied as explicit joint torques: the
setpoint moves towards the frame's angle at no more than the speed limit,
torque = clip(k (setpoint - q) + c (setpoint speed - qdot), +-stall).

Usage: mujoco_physics.py URDF TABLE.json [--cycles N] [--friction MU]
       [--dt S] [--stiffness NM_PER_RAD] [--damping NMS_PER_RAD]
       [--stall NM] [--max-speed DEG_S] [--settle S] [--contact-timeconst S]
"""

import argparse
import json
import math
import sys

import mujoco
import numpy as np

TOUCH_M = 1e-4  # closer than this to the floor: touching (as spider-kit)
# Friction while the robot settles (the first half of --settle), as
# spider-kit's frictionless settling; MuJoCo's solver diverges at exactly 0.
SLIDE_FRICTION = 0.001


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf")
    ap.add_argument("table")
    ap.add_argument("--cycles", type=int, default=2)
    ap.add_argument("--friction", type=float, default=1.0)
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--stiffness", type=float, default=0.1745 * 180 / math.pi)
    ap.add_argument("--damping", type=float, default=0.0017 * 180 / math.pi)
    ap.add_argument("--stall", type=float, default=1.1)
    ap.add_argument("--max-speed", type=float, default=300.0)
    ap.add_argument("--settle", type=float, default=1.0)
    # MuJoCo's contacts are soft (solref time constant 0.02 s: the stance
    # feet sink about 1 mm and the body rolls towards a lifted leg); rapier's
    # are nearly rigid. The default is the stiffest MuJoCo allows, 2 steps.
    ap.add_argument("--contact-timeconst", type=float, default=None)
    # MuJoCo's friction is soft too: a stance foot under load creeps at a
    # speed that grows with its tangential force. Post-solver no-slip
    # iterations remove that creep (docs/physics.md#cross-check).
    ap.add_argument("--noslip-iterations", type=int, default=0)
    a = ap.parse_args()

    table = json.load(open(a.table))
    frames = table["frames"]
    n = len(frames)
    period = table["frame_period_ms"] / 1000.0
    stride = table["stride_mm"]
    dx, dy = table["direction_body"]
    commands = [np.radians(np.array(f["joints_deg"], dtype=float).reshape(12)) for f in frames]

    timeconst = a.contact_timeconst if a.contact_timeconst is not None else 2 * a.dt
    spec = mujoco.MjSpec.from_string(open(a.urdf).read())
    spec.option.timestep = a.dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.noslip_iterations = a.noslip_iterations
    base = spec.body("base_link")
    base.add_freejoint()
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[50, 50, 0.1],
        friction=[a.friction, 0.005, 0.0001])
    for g in spec.geoms:
        g.friction = [a.friction, 0.005, 0.0001]
        g.solref = [timeconst, 1.0]
    model = spec.compile()
    data = mujoco.MjData(model)

    names = [f"L{k // 3 + 1}{k % 3 + 1}" for k in range(12)]
    qadr = [model.joint(nm).qposadr[0] for nm in names]
    vadr = [model.joint(nm).dofadr[0] for nm in names]
    floor = model.geom("floor").id
    # The foot spheres: sphere geoms of each tibia (the foot link is fused).
    feet = []
    for i in range(1, 5):
        body = model.body(f"leg{i}_tibia").id
        spheres = [g for g in range(model.ngeom)
                   if model.geom_bodyid[g] == body and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE]
        if len(spheres) != 1:
            print(f"leg{i}: {len(spheres)} foot spheres", file=sys.stderr)
            return 2
        feet.append(spheres[0])
    radius = [model.geom_size[g][0] for g in feet]

    q0 = commands[0]
    data.qpos[2] = 0.5
    data.qpos[3:7] = [1, 0, 0, 0]
    for k in range(12):
        data.qpos[qadr[k]] = q0[k]
    mujoco.mj_kinematics(model, data)
    lowest = min(data.geom_xpos[g][2] - r for g, r in zip(feet, radius))
    data.qpos[2] -= lowest - 0.001
    rigid_height_mm = (data.qpos[2] - 0.001) * 1000
    mujoco.mj_forward(model, data)
    settled = None

    def contact_dist(geom):
        best = None
        for c in data.contact[: data.ncon]:
            if {c.geom1, c.geom2} == {geom, floor}:
                best = c.dist if best is None else min(best, c.dist)
        return best

    def rpy():
        w, x, y, z = data.qpos[3:7]
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return roll, pitch, yaw

    vmax = math.radians(a.max_speed)
    setpoint = q0.copy()
    settle = round(a.settle / a.dt)
    play = round(a.cycles * n * period / a.dt)
    cycles, swings = [], []
    start = None
    open_swing = None
    yaw0 = rpy()[2]
    ux = dx * math.cos(yaw0) - dy * math.sin(yaw0)
    uy = dx * math.sin(yaw0) + dy * math.cos(yaw0)

    def close_cycle():
        if start is None:
            return
        p0, c = start
        ddx = (data.qpos[0] - p0[0]) * 1000
        ddy = (data.qpos[1] - p0[1]) * 1000
        c["advance_mm"] = ddx * ux + ddy * uy
        c["drift_mm"] = -ddx * uy + ddy * ux
        c["stride_ratio"] = c["advance_mm"] / stride

    slide = settle // 2
    friction_geoms = feet + [floor]

    def set_friction(mu):
        for g in friction_geoms:
            model.geom_friction[g][0] = mu

    if slide > 0:
        set_friction(SLIDE_FRICTION)
    others = {}
    sat = np.zeros(12)
    nplay = 0
    last_cycle = 0
    for step in range(settle + play):
        if step == slide and slide > 0:
            set_friction(a.friction)
        playing = step >= settle
        t = (step - settle) * a.dt if playing else 0.0
        g = int(math.floor(t / period + 1e-9)) if playing else 0
        cycle, frame = g // n + 1, g % n
        cmd = commands[frame]
        stepmax = vmax * a.dt
        move = np.clip(cmd - setpoint, -stepmax, stepmax)
        setpoint = setpoint + move
        v = move / a.dt
        q = np.array([data.qpos[i] for i in qadr])
        qd = np.array([data.qvel[i] for i in vadr])
        tau = np.clip(a.stiffness * (setpoint - q) + a.damping * (v - qd), -a.stall, a.stall)
        data.qfrc_applied[:] = 0
        for k in range(12):
            data.qfrc_applied[vadr[k]] = tau[k]
        if playing and cycle != last_cycle:
            close_cycle()
            c = {"cycle": cycle, "max_roll_deg": 0.0, "max_pitch_deg": 0.0}
            cycles.append(c)
            start = ((data.qpos[0], data.qpos[1]), c)
            last_cycle = cycle
        mujoco.mj_step(model, data)
        if step == settle - 1:
            settled = {
                "body_height_mm": data.qpos[2] * 1000,
                "rigid_height_mm": rigid_height_mm,
                "feet_gap_mm": [(data.geom_xpos[g][2] - r) * 1000 for g, r in zip(feet, radius)],
                "torque_nm": [float(t) for t in tau],
            }
        if not playing:
            continue
        for con in data.contact[: data.ncon]:
            pair = {con.geom1, con.geom2}
            if floor in pair and con.dist < TOUCH_M:
                other = (pair - {floor}).pop()
                if other not in feet:
                    name = model.body(model.geom_bodyid[other]).name
                    others[name] = others.get(name, 0) + 1
        sat += np.abs(tau) >= a.stall
        nplay += 1
        roll, pitch, _ = rpy()
        c = cycles[-1]
        c["max_roll_deg"] = max(c["max_roll_deg"], abs(math.degrees(roll)))
        c["max_pitch_deg"] = max(c["max_pitch_deg"], abs(math.degrees(pitch)))
        f = frames[frame]
        leg = f.get("swing_leg")
        if f["phase"] == "carry" and leg:
            i = leg - 1
            gap = (data.geom_xpos[feet[i]][2] - radius[i]) * 1000
            d = contact_dist(feet[i])
            touched = d is not None and d < TOUCH_M
            if open_swing != (cycle, leg):
                open_swing = (cycle, leg)
                swings.append({"cycle": cycle, "leg": leg, "min_clearance_mm": gap, "touched": False})
            s = swings[-1]
            s["min_clearance_mm"] = min(s["min_clearance_mm"], gap)
            s["touched"] = s["touched"] or touched
        else:
            open_swing = None
    close_cycle()
    json.dump({"engine": f"mujoco {mujoco.__version__}", "settled": settled, "cycles": cycles,
               "swings": swings, "other_contacts_steps": others,
               "saturated_fraction": [float(x) / max(nplay, 1) for x in sat]},
              sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
