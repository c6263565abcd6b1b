"""Identification's targets (README, "Identification"; docs/method.md §17).

Run:  python benchmarks/identification.py [--seeds 20] [--robots ur5 panda] [--skip-run]

Prints Markdown tables:

1. the designed excitation's condition number next to the default excitation's
   (``adaptive-rfpt excite``);
2. noise-free logs written by ``adaptive-rfpt run`` (10 s of the designed
   excitation at dt = 0.1 ms, logged at 1 kHz, a plant with perturbed inertias and viscous +
   Coulomb friction on every joint, the URDF written with ``identified.urdf``'s
   writer): the largest relative error of a base parameter and of a friction
   parameter;
3. noisy logs (12 s at 1 kHz of the plant following the designed 0.1 Hz,
   5-harmonic motion exactly: torque noise 1 % of each joint's RMS torque,
   positions quantised to 2^20 counts per turn, velocity noise 2e-3 rad/s, no
   acceleration), medians over the seeds: the rigid-body torque error of
   ``identified.urdf`` on 300 random states, the base parameters' and the
   friction's relative errors (parameters larger than 1e-3 of the largest),
   the held-out torque RMS over the noise level (least squares and the
   physical fit) and whether every link is physical; ``identified.urdf`` in
   Pinocchio and MuJoCo against the log's held-out torques;
4. the warm start: ur5 from the identification of a noisy log against the
   1.5x model, max |e| over [0, 1] s (``adaptive-rfpt run``);
5. the time to identify 10 s at 1 kHz of panda (7 joints).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from adaptive_rfpt.dynamics import RigidBodyDynamics, random_states
from adaptive_rfpt.dynamics.mujoco_dynamics import MuJoCoDynamics, robot_urdf_text
from adaptive_rfpt.identification import IdentifySettings, identify, read_log
from adaptive_rfpt.identification.excitation import (
    ExcitationSettings,
    design_excitation,
    write_excitation,
)
from adaptive_rfpt.identification.outputs import urdf_text, write_outputs
from adaptive_rfpt.identification.synthetic import inverse_dynamics_log, with_sensor_noise
from adaptive_rfpt.identification.urdf_writer import identified_urdf
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.simulation.result import SimulationResult

FRICTION = (1.5, 0.8)  # F_v [N m s/rad], F_c [N m] on every joint
PERTURBATION = {"sigma": 0.2, "com_sigma": 0.01, "seed": 3}


def cli(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "adaptive_rfpt", *args], check=True,
                   stdout=subprocess.DEVNULL)


def relative_errors(fit, plant, robot):
    values = {f"{j}.F_v": FRICTION[0] for j in robot.joint_names} | {
        f"{j}.F_c": FRICTION[1] for j in robot.joint_names}
    truth = fit.space.parameters_of(plant, values)
    names = fit.space.names
    friction = np.array([name.endswith((".F_v", ".F_c")) for name in names])
    big = np.abs(truth) > 1e-3 * np.max(np.abs(truth[~friction]))
    rel = np.abs(fit.theta - truth) / np.where(truth != 0, np.abs(truth), 1.0)
    return rel[~friction & big], rel[friction]


def plant_urdf(robot, plant_robot) -> str:
    phi = RigidBodyDynamics(plant_robot).inertial_parameters()
    return identified_urdf(robot_urdf_text(robot), robot.joint_names, phi,
                           locked_joints=(robot.spec or {}).get("lock_joints") or (),
                           name_suffix="_plant")


def excitation_table(robots, work: Path) -> dict:
    print("\n## Excitation: condition number of the stacked base regressor\n")
    print("| robot | designed (Fourier, 5 harmonics, 0.1 Hz) | default excitation | ratio | "
          "design time [s] |")
    print("|---|---|---|---|---|")
    out = {}
    for name in robots:
        robot = load_robot(name)
        start = time.perf_counter()
        exc = design_excitation(robot, ExcitationSettings())
        elapsed = time.perf_counter() - start
        path = write_excitation(exc, work / f"{name}-traj.toml", name)
        out[name] = (exc, path)
        print(f"| {name} | {exc.condition:.3g} | {exc.default_condition:.4g} | "
              f"{exc.default_condition / exc.condition:.3g} | {elapsed:.0f} |", flush=True)
    return out


def noise_free_table(robots, excitations, work: Path) -> None:
    print("\n## Noise-free logs written by adaptive-rfpt run "
          "(10 s, dt = 0.1 ms, logged at 1 kHz)\n")
    print("| robot | base parameters | max relative error | friction max relative error | "
          "identify [s] |")
    print("|---|---|---|---|---|")
    for name in robots:
        robot = load_robot(name)
        plant_robot = perturbed(robot, **PERTURBATION)
        urdf = work / f"{name}-plant.urdf"
        urdf.write_text(plant_urdf(robot, plant_robot))
        plant = RigidBodyDynamics(load_robot(str(urdf)))
        joints = ",".join(str(j) for j in range(robot.n))
        traj = excitations[name][1]
        cli("run", "--robot", str(urdf), "--set", f'trajectory={{type="fourier", '
            f'file="{traj}"}}', "--friction", f"viscous:{joints}:{FRICTION[0]}:"
            f"coulomb={FRICTION[1]}", "--duration", "10", "--dt", "1e-4", "--log-every", "10",
            "--out", str(work / f"{name}-run"), "--no-figures", "--no-replay", "-q",
            "--no-saturation")
        log = read_log(work / f"{name}-run" / "result.npz", plant.joint_names)
        start = time.perf_counter()
        fit = identify(log, load_robot(str(urdf)), IdentifySettings(physical=False))
        elapsed = time.perf_counter() - start
        base, friction = relative_errors(fit, plant, robot)
        print(f"| {name} | {fit.space.dim} | {base.max():.2g} | {friction.max():.2g} | "
              f"{elapsed:.1f} |", flush=True)


def noisy_seed(robot, plant, clean, seed, states, reference):
    log = with_sensor_noise(clean, seed=seed)
    fit = identify(log, robot)
    base, friction = relative_errors(fit, plant, robot)
    model = RigidBodyDynamics(load_robot(urdf_text(fit)))
    predicted = np.array([model.inverse_dynamics(*s) for s in states])
    torque = np.linalg.norm(predicted - reference) / np.linalg.norm(reference)
    noise = 0.01 * np.sqrt(np.mean(clean.tau ** 2, axis=0))
    ls = float(np.sqrt(np.mean((fit.held_raw_rms / noise) ** 2)))
    physical = float(np.sqrt(np.mean((fit.physical_held_raw_rms / noise) ** 2)))
    return dict(torque=torque, base=float(np.median(base)), friction=float(np.median(friction)),
                ls=ls, physical=physical, links=bool(np.all(fit.physical.min_eigenvalues > 0)),
                fit=fit)


def engines_check(fit, robot_path_text: str, friction_joints) -> tuple[float, float, float]:
    """Held-out RMS error of the log's torques (as logged) predicted by the physical
    fit, by identified.urdf in Pinocchio and in MuJoCo (rigid body + the URDF's
    damping and friction), relative to the logged torque's RMS."""
    robot = load_robot(robot_path_text)
    pin_model = RigidBodyDynamics(robot)
    mj_model = MuJoCoDynamics(robot)
    st = fit.states
    rows = slice(st.edge + fit.fit_samples, len(st.t) - st.edge)
    q, dq, ddq, tau = st.q[rows], st.dq[rows], st.ddq[rows], st.tau[rows]
    friction = robot.model.damping * dq + robot.model.friction * np.tanh(dq / 1e-3)
    out = []
    for engine in (pin_model, mj_model):
        predicted = np.array([engine.inverse_dynamics(a, b, c) for a, b, c in zip(q, dq, ddq,
                                                                                strict=True)])
        out.append(float(np.linalg.norm(predicted + friction - tau) / np.linalg.norm(tau)))
    own = float(np.linalg.norm(fit.physical_raw_prediction - tau) / np.linalg.norm(tau))
    return own, out[0], out[1]


def noisy_table(robots, excitations, seeds: int) -> dict:
    print(f"\n## Noisy logs (12 s at 1 kHz, medians over {seeds} seeds)\n")
    print("| robot | rigid-body torque error of identified.urdf | base parameters | friction | "
          "held-out RMS / noise, least squares | physical fit | every link physical | "
          "identify [s] |")
    print("|---|---|---|---|---|---|---|---|")
    kept = {}
    for name in robots:
        robot = load_robot(name)
        plant = RigidBodyDynamics(perturbed(robot, **PERTURBATION))
        traj = excitations[name][0].trajectory()
        clean = inverse_dynamics_log(plant, traj, 12.0, 1000.0,
                                     friction={j: FRICTION for j in robot.joint_names})
        states = random_states(plant, 300, seed=2024)
        reference = np.array([plant.inverse_dynamics(*s) for s in states])
        rows, times = [], []
        for seed in range(seeds):
            start = time.perf_counter()
            rows.append(noisy_seed(robot, plant, clean, seed, states, reference))
            times.append(time.perf_counter() - start)
        med = {k: float(np.median([r[k] for r in rows])) for k in
               ("torque", "base", "friction", "ls", "physical")}
        links = all(r["links"] for r in rows)
        print(f"| {name} | {100 * med['torque']:.3f} % | {100 * med['base']:.2f} % | "
              f"{100 * med['friction']:.2f} % | {med['ls']:.3f} | {med['physical']:.3f} | "
              f"{'yes' if links else 'no'} | {np.median(times):.1f} |", flush=True)
        kept[name] = rows[0]["fit"]
    print("\n### identified.urdf in Pinocchio and MuJoCo (seed 0): held-out torque error "
          "relative to the logged torque's RMS\n")
    print("| robot | physical fit | identified.urdf, Pinocchio | identified.urdf, MuJoCo |")
    print("|---|---|---|---|")
    for name, fit in kept.items():
        own, pin_err, mj_err = engines_check(fit, urdf_text(fit), fit.robot.joint_names)
        print(f"| {name} | {own:.4g} | {pin_err:.4g} | {mj_err:.4g} |", flush=True)
    return kept


def warm_start(excitations, work: Path) -> None:
    print("\n## Warm start: ur5, max |e| over [0, 1] s (adaptive-rfpt run --robot ur5)\n")
    robot = load_robot("ur5")
    plant = RigidBodyDynamics(robot)  # the run's plant: the URDF's own ur5
    clean = inverse_dynamics_log(plant, excitations["ur5"][0].trajectory(), 12.0, 1000.0,
                                 friction={j: FRICTION for j in robot.joint_names})
    fit = identify(with_sensor_noise(clean, seed=0), robot)
    write_outputs(fit, work / "warm", "noisy ur5 log", figure=False)
    errors = {}
    for label, options in (("1.5x model", ["--model-error", "1.5"]),
                           ("identified (noisy log)", ["--model-parameters",
                                                       str(work / "warm" / "parameters.toml")])):
        out = work / f"warm-{len(errors)}"
        cli("run", "--robot", "ur5", *options, "--duration", "1", "--out", str(out),
            "--no-figures", "--no-replay", "-q")
        errors[label] = float(np.max(SimulationResult.load(out / "result.npz")
                                     .max_abs_error(0.0, 1.0)))
    print("| start | max \\|e\\| [rad] |")
    print("|---|---|")
    for label, value in errors.items():
        print(f"| {label} | {value:.3g} |")
    first, second = errors.values()
    print(f"\nratio: {first / second:.3g}", flush=True)


def speed(excitations) -> None:
    print("\n## Speed: 10 s at 1 kHz of panda (7 joints), noisy, no acceleration\n")
    robot = load_robot("panda")
    plant = RigidBodyDynamics(perturbed(robot, **PERTURBATION))
    clean = inverse_dynamics_log(plant, excitations["panda"][0].trajectory(), 10.0, 1000.0,
                                 friction={j: FRICTION for j in robot.joint_names})
    log = with_sensor_noise(clean, seed=1)
    stages = {}
    start = time.perf_counter()
    fit = identify(log, robot, progress=lambda stage, f: stages.setdefault(
        stage, time.perf_counter() - start))
    total = time.perf_counter() - start
    print(f"identify: {total:.2f} s ({fit.space.dim} parameters, {len(fit.t)} samples); "
          "stage start times: " + ", ".join(f"{k} {v:.2f} s" for k, v in stages.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    parser.add_argument("--skip-run", action="store_true",
                        help="skip the noise-free logs of adaptive-rfpt run and the warm start")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        excitations = excitation_table(args.robots, work)
        if not args.skip_run:
            noise_free_table(args.robots, excitations, work)
        noisy_table(args.robots, excitations, args.seeds)
        if not args.skip_run and "ur5" in args.robots:
            warm_start(excitations, work)
        if "panda" in args.robots:
            speed(excitations)


if __name__ == "__main__":
    main()
