"""What the loop reports besides its stop rules: the runaway guard's exact bound and message, the likely cause it
names, a stop on request, the observers' calls, the fallback event, the run-level metrics and the twists of an
arm, against a fake plant whose command is scripted, so that every expected number is computed by hand.

These tests were written against the surviving mutants of `python tools/mutation.py 'vsredund.servo*'`; each
comment names the mutation a check kills (tests/MUTATION.md)."""

from __future__ import annotations

import numpy as np

from vsredund.control import ControlStep, DenseProjector
from vsredund.errors import ServoStop
from vsredund.metrics import compute_metrics
from vsredund.plant import Applied, JointInfo, Measurement, PlantInfo, PlantReport
from vsredund.servo import Outcome, ServoLoop, Stopped

N = 6


class Plant:
    """x ← x + J_cam·q̇·dt·scale; measures s = x (6 features), with joints when `J_cam` is given."""

    def __init__(self, x0, *, J_cam=None, Z=(1.0, 1.0, 1.0), scale=1.0, report=None):
        self.x, self.J_cam, self.Z, self.scale, self._report = np.array(x0, float), J_cam, np.array(Z), scale, report
        self.applied, self.halts = 0, 0

    def info(self):
        joints = None
        if self.J_cam is not None:
            names = tuple(f"j{i + 1}" for i in range(N))
            joints = JointInfo(names, np.full(N, -np.pi), np.full(N, np.pi), np.full(N, 10.0))
        return PlantInfo(n_dof=N, corners_target_m=np.zeros((3, 3)), T_world_target=np.eye(4), joints=joints)

    def measure(self):
        q = None if self.J_cam is None else 0.1 + self.x  # any joint positions, distinct per iteration
        proximity = None if self.J_cam is None else "near"  # a stand-in the fake controller only hands back
        return Measurement(
            s=self.x.copy(), Z=self.Z, T_cam_target=np.eye(4), q=q, J_cam=self.J_cam, proximity=proximity
        )

    def apply(self, qdot, dt_s):
        self.applied += 1
        twist = self.scale * (qdot if self.J_cam is None else self.J_cam @ qdot)
        self.x = self.x + twist * dt_s
        return Applied(twist_cam=twist, qdot=self.scale * qdot, scale=self.scale)

    def halt(self):
        self.halts += 1

    def report(self):
        return self._report or PlantReport()


class Task:
    """e = s (s* = 0), J = `L` (the identity by default); `Z_star` only when given, like the point task."""

    s_star = np.zeros(N)

    def __init__(self, L=None, Z_star=None):
        self.L = np.eye(N) if L is None else L
        if Z_star is not None:
            self.Z_star = np.array(Z_star)

    def compute_error(self, ctx):
        return ctx.measurement.s - self.s_star

    def compute_jacobian(self, ctx):
        return self.L


class Scripted:
    """q̇_main = −0.5·e plus a fixed `extra` command; `degenerate` at the listed iterations; secondary tasks
    `tasks`; `gain` reported in the step."""

    def __init__(self, extra=(0.0,) * N, *, gain=0.5, degenerate_at=(), tasks=(), secondary=(0.0,) * N, law=-0.5):
        self.extra, self.gain, self.degenerate_at, self.tasks = np.array(extra, float), gain, degenerate_at, tasks
        self.secondary, self.k, self.law, self.calls = np.array(secondary, float), 0, law, []

    def compute(self, e, J, ctx):
        self.calls.append((ctx.q, ctx.J_cam, ctx.proximity))
        main = self.law * e + self.extra
        degenerate, self.k = self.k in self.degenerate_at, self.k + 1
        g = self.secondary if self.tasks else None
        P = DenseProjector(np.eye(N))
        qdot = main + self.secondary
        norm = float(np.linalg.norm(e))
        return ControlStep(qdot, main, self.secondary, g, P, norm, 0.0, 0.0, 0.0, self.gain, degenerate)


def _loop(plant, controller, task=None, **kwargs):
    kwargs = {"dt_s": 1.0, "max_iterations": 50, "tolerance": 1e-3, **kwargs}
    return ServoLoop(plant, controller, task or Task(), **kwargs)


E0 = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]


# --- the runaway guard: bounds, strict; the message names the broken bound and the likely cause -------------


def test_a_linear_speed_at_the_bound_passes_and_above_it_stops_with_the_gain_as_cause():
    # iteration 0 commands v = −0.5·1 + 10.5 = 10 m/s along x: exactly the 10 m/s bound, not beyond it.
    # Kills `v @ v > bound²` → `>=` (the loop's test) — the run goes on.
    # ω_x = 0.5 rad/s (no angular bound) must not count in ‖v‖. Kills: v = twist[:4] in the loop's test.
    at_bound = _loop(Plant(E0), Scripted([10.5, 0, 0, 0.5, 0, 0], gain=1.0), max_command_linear_speed_mps=10.0)
    traj = at_bound.run()
    assert "runaway" not in (traj.stop_reason or "")
    # 10.5 + 0.5 = 11 m/s > 10: stopped at iteration 0, λ·dt = 1·1 = 1 ≥ 1 is the cause (the boundary of the
    # rule). Kills: `gain_dt >= 1` → `> 1` or `>= 2`; the linear norm over twist[:4] (ω_x = 1 would count);
    # `v_mps > bound` → `>=` cannot be told apart here (the loop already decided v > bound), see MUTATION.md.
    plant = Plant(E0)
    loop = _loop(plant, Scripted([11.5, 0, 0, 1.0, 0, 0], gain=1.0), max_command_linear_speed_mps=10.0)
    traj = loop.run()
    assert traj.stop_reason == (
        "runaway command at iteration 0: ‖v‖ = 11 m/s > 10 m/s (likely cause: gain too high: lambda = 1 1/s "
        "with dt = 1 s gives lambda·dt = 1 >= 1 (lower [controller] gain or dt))"
    )
    assert plant.applied == 0 and plant.halts == 1


def test_an_angular_speed_beyond_its_bound_is_reported_in_deg_per_s():
    # ω = (0, 0, 0, 2, 0, 0.5) rad/s: ‖ω‖ = √4.25 = 2.0616 rad/s = 118.1 deg/s > 1 rad/s = 57.30 deg/s;
    # v = 0.5 m/s (only the −λe part along x). Kills: ‖ω‖ over twist[4:] (it would give 0.5 rad/s = 28.6 deg/s).
    loop = _loop(Plant(E0), Scripted([0, 0, 0, 2.0, 0, 0.5]), max_command_angular_speed_rad_s=1.0)
    reason = loop.run().stop_reason
    assert reason is not None and reason.startswith(
        "runaway command at iteration 0: ‖ω‖ = 118 deg/s > 57.3 deg/s (likely cause: "
    )


def test_a_joint_speed_beyond_its_bound_names_the_joint_counted_from_1():
    # An arm whose camera twist is J_cam·q̇ with J_cam = I: q̇ = (−0.5, 0, 3, 0, 0, 0): joint 3 at 3 rad/s > 2.
    # Kills: the joint index i − 1 or i + 2; argmax of something else than |q̇|.
    loop = _loop(Plant(E0, J_cam=np.eye(N)), Scripted([0, 0, 3.0, 0, 0, 0]), max_command_joint_speed_rad_s=2.0)
    reason = loop.run().stop_reason
    assert reason is not None and reason.startswith("runaway command at iteration 0: |q̇_3| = 3 rad/s > 2 rad/s ")
    # |q̇_3| exactly at the 3 rad/s bound passes (the bound is strict)
    loop = _loop(Plant(E0, J_cam=np.eye(N)), Scripted([0, 0, 3.0, 0, 0, 0]), max_command_joint_speed_rad_s=3.0)
    assert "runaway" not in (loop.run().stop_reason or "")


def test_the_message_names_the_bound_actually_broken_when_another_speed_sits_at_its_own_bound():
    # v = 10 m/s exactly at its bound (not broken) while ‖ω‖ = 2 rad/s breaks 1 rad/s: the message is about ω.
    # Kills: `v_mps > bound` → `>=` in the message, which would report the unbroken linear bound.
    loop = _loop(
        Plant(E0),
        Scripted([10.5, 0, 0, 2.0, 0, 0]),
        max_command_linear_speed_mps=10.0,
        max_command_angular_speed_rad_s=1.0,
    )
    assert "‖ω‖ = 115 deg/s > 57.3 deg/s" in (loop.run().stop_reason or "")
    # ‖ω‖ = 1 rad/s exactly at its bound, joint 4 at 1 rad/s beyond 0.75: the message is about the joint.
    # Kills: `w_rad_s > bound` → `>=` in the message.
    loop = _loop(
        Plant(E0, J_cam=np.eye(N)),
        Scripted([0.5, 0, 0, 1.0, 0, 0]),
        max_command_angular_speed_rad_s=1.0,
        max_command_joint_speed_rad_s=0.75,
    )
    assert "|q̇_4| = 1 rad/s > 0.75 rad/s" in (loop.run().stop_reason or "")
    # ‖ω‖ = 1 rad/s exactly at its bound alone passes. Kills: `w @ w > bound²` → `>=` in the loop's test.
    loop = _loop(Plant(E0), Scripted([0.5, 0, 0, 1.0, 0, 0]), max_command_angular_speed_rad_s=1.0, max_iterations=1)
    assert loop.run().stop_reason is None


def _cause(**kwargs):
    """The likely cause named for a 20 m/s command at iteration 0 (bound 1 m/s), λ = 0.5, dt = 1."""
    task = kwargs.pop("task", None)
    goal = kwargs.pop("goal_depths_m", None)
    plant = Plant(E0, **kwargs)
    loop = _loop(plant, Scripted([20.0, 0, 0, 0, 0, 0]), task, max_command_linear_speed_mps=1.0, goal_depths_m=goal)
    reason = loop.run().stop_reason
    assert reason is not None
    return reason.split("(likely cause: ", 1)[1]


def test_the_likely_cause_is_a_depth_below_1_cm_now_then_at_the_goal():
    assert _cause(Z=(1.0, 0.005, 2.0)).startswith("a degenerate depth: Z = 0.005 m, the target on or behind")
    # exactly 1 cm is not degenerate (the rule is Z < 1 cm). Kills: `<` → `<=` on the depth and the goal depth.
    assert not _cause(Z=(1.0, 0.01, 2.0)).startswith("a degenerate depth")
    goal = _cause(goal_depths_m=np.array([0.5, 0.002]))
    assert goal.startswith("a degenerate goal depth: Z* = 0.002 m, the goal pose almost on the camera")
    assert not _cause(goal_depths_m=np.array([0.5, 0.01])).startswith("a degenerate goal depth")


def test_otherwise_the_likely_cause_names_the_jacobians_smallest_and_largest_singular_values():
    # J = diag(3, 2, 1, 1, 1, 0.25): singular values 3 ≥ … ≥ 0.25, λ·dt = 0.5 < 1.
    # Kills: sigma[min(J.shape) − 2] (would be 1), sigma[1] for the largest (would be 2), and the text mutated.
    cause = _cause(task=Task(L=np.diag([3.0, 2.0, 1.0, 1.0, 1.0, 0.25])))
    assert cause == (
        "a near-singular task Jacobian (smallest singular value 0.25, largest 3): typically the target seen from "
        "behind or edge-on, or an interaction-matrix depth choice ([controller] depth) that is singular at this "
        "pose; check [camera] start / goal, the target pose and dt)"
    )


# --- a stop on request, observers, events and run-level metrics ----------------------------------------------


class Recorder:
    def __init__(self, loop=None, stop_after=None):
        self.loop, self.stop_after = loop, stop_after
        self.started, self.info, self.rows, self.outcomes, self.finished = None, None, [], [], None

    def on_start(self, info, columns, task):
        self.started, self.info = list(columns), info

    def on_iteration(self, it, row):
        self.rows.append((it.k, row.copy()))
        self.outcomes.append(it.outcome)
        if self.stop_after is not None and it.k == self.stop_after:
            self.loop.request_stop("SIGTERM")

    def on_finish(self, trajectory):
        self.finished = trajectory


def test_a_stop_requested_during_iteration_2_ends_the_run_before_iteration_3_and_halts():
    plant = Plant(E0)
    loop = _loop(plant, Scripted())
    observer = Recorder(loop, stop_after=2)
    loop.observers.append(observer)
    traj = loop.run()
    assert traj.interrupted and not traj.converged and plant.halts == 1
    assert traj.stop_reason == "interrupted by SIGTERM before iteration 3"
    assert traj.events == ["interrupted: interrupted by SIGTERM before iteration 3 (3 iterations recorded)"]
    # the observers saw every row, the columns first and the trajectory last
    assert observer.started == traj.columns and observer.finished is traj and observer.info.n_dof == N
    assert [k for k, _ in observer.rows] == [0, 1, 2]
    np.testing.assert_array_equal(np.array([r for _, r in observer.rows]), traj.data)


def test_fallback_iterations_are_counted_with_the_first_one_and_events_come_in_order():
    report = PlantReport(metrics={"contacts": 2, "taught_error_px": 0.5}, events=("plant event",))
    plant = Plant(E0, report=report)
    loop = _loop(plant, Scripted(degenerate_at=(0, 3)), max_iterations=6, extra_metrics={"taught_error_px": 0.1})
    traj = loop.run()
    # first at 0, not at 3. Kills: the "no fallback yet" test `< 0` → `<= 0` or `< 1`.
    assert traj.events == [
        "norm operator singular (e = 0 or e in Ker(J^T)) at 2 iteration(s), first at 0: "
        "classical law/projector used there",
        "plant event",
    ]
    np.testing.assert_array_equal(traj["fallback"], [1, 0, 0, 1, 0, 0])
    # without a secondary task there is no g: the ratio is 0. Kills: 1.0 for a missing g.
    np.testing.assert_array_equal(traj["pg_norm_ratio"], np.zeros(6))
    # the plant's report wins over the loop's own facts of the same name
    assert dict(traj.extra_metrics) == {"taught_error_px": 0.5, "contacts": 2}
    assert not traj.has_secondary and traj.stop_reason is None and plant.halts == 0
    # the budget ran out: neither converged nor interrupted (False, not None); kept in memory (no
    # streamed_rows); dt, s* and the band as the loop's. Kills: those Trajectory fields wired to None.
    assert traj.converged is False and traj.interrupted is False and traj.streamed_rows is None
    assert traj.dt_s == 1.0 and traj.s_star is loop.task.s_star and traj.band_rho is None


def test_time_twists_and_the_saturation_factor_of_an_arm_row():
    # J_cam = 2·I, the plant scales every command by 0.5; q̇_main = −0.5·e, q̇_sec = P g = (0, 0.1, 0, 0, 0, 0).
    # Row 0 (e = (1, 0, …)): total twist = 0.5·2·q̇ = (−0.5, 0.1, 0, …); main = 0.5·2·q̇_main = (−0.5, 0, …);
    # secondary = 0.5·2·(0, 0.1, …); time = k·dt = 0. Row 1 at t = 0.25 s.
    plant = Plant(E0, J_cam=2.0 * np.eye(N), scale=0.5)
    g = [0.0, 0.1, 0.0, 0.0, 0.0, 0.0]
    loop = _loop(plant, Scripted(tasks=("a task",), secondary=g), dt_s=0.25, max_iterations=2)
    traj = loop.run()
    np.testing.assert_allclose(traj["time"], [0.0, 0.25])
    np.testing.assert_allclose(traj.twist()[0], [-0.5, 0.1, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(traj.twist("main_")[0], [-0.5, 0, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(traj.twist("sec_")[0], [0, 0.1, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(traj["saturation_scale"], [0.5, 0.5])
    # ‖P g‖ / ‖g‖ = 1 (P = I)
    np.testing.assert_allclose(traj["pg_norm_ratio"], [1.0, 1.0])
    # the applied joint velocities are the plant's (scaled) ones: 0.5·(−0.5, 0.1, 0, …)
    np.testing.assert_allclose(traj.block("qdot", N)[0], [-0.25, 0.05, 0, 0, 0, 0], atol=1e-15)
    # the measured joint positions, 0.1 + x_0. Kills: q not recorded (`q = None`, `q is None`).
    np.testing.assert_allclose(traj.block("q", N)[0], [1.1, 0.1, 0.1, 0.1, 0.1, 0.1])
    assert traj.has_secondary


def test_free_camera_rows_carry_the_saturation_factor_and_a_zero_g_has_ratio_0():
    # The plant scales by 0.5: main twist = 0.5·q̇_main = 0.5·(−0.5, 0, …). Kills: `scale / q̇_main`.
    # g = 0 (a secondary task that asks nothing): ‖P g‖/‖g‖ is 0, not 0/0. Kills: the zero-g guard `>` → `>=`,
    # always taken, or 1.0 for it.
    plant = Plant(E0, scale=0.5)
    traj = _loop(plant, Scripted(tasks=("a task",)), max_iterations=1).run()
    np.testing.assert_allclose(traj.twist("main_")[0], [-0.25, 0, 0, 0, 0, 0])
    assert traj["pg_norm_ratio"][0] == 0.0 and traj.has_secondary


def test_a_converged_arm_row_logs_the_commanded_twists_unscaled():
    # e = 1e-4 < tolerance at iteration 0: nothing applied, the row logs J_cam·q̇ with scale 1 (not the
    # plant's 0.5). Kills: the converged twists carrying another factor than 1.
    plant = Plant([1e-4, 0, 0, 0, 0, 0], J_cam=2.0 * np.eye(N), scale=0.5)
    traj = _loop(plant, Scripted()).run()
    assert traj.converged and plant.applied == 0
    np.testing.assert_allclose(traj.twist("main_")[0], [-1e-4, 0, 0, 0, 0, 0], rtol=1e-12)
    assert traj["saturation_scale"][0] == 1.0


def test_the_controller_gets_the_measured_joints_and_proximity():
    # Kills: q or proximity not handed to the controller (the joint-limit and obstacle tasks need them).
    plant = Plant(E0, J_cam=np.eye(N))
    controller = Scripted()
    _loop(plant, controller, max_iterations=1).run()
    ((q, J_cam, proximity),) = controller.calls
    np.testing.assert_array_equal(q, 0.1 + np.array(E0))
    assert J_cam is plant.J_cam and proximity == "near"


def test_a_lost_measurement_is_a_stop_of_that_iteration():
    plant = Plant(E0)
    plant.measure = lambda: (_ for _ in ()).throw(ServoStop("target lost"))
    assert _loop(plant, Scripted()).step(4) == Stopped(4, "target lost at iteration 4")  # Kills: Stopped(None, …)


def test_the_error_at_the_tolerance_or_at_the_divergence_bound_is_neither_converged_nor_diverged():
    # ‖e_0‖ = 1e-3 = tolerance: not converged (the rule is ‖e‖ < tolerance). Kills: `<` → `<=`.
    traj = _loop(Plant([1e-3, 0, 0, 0, 0, 0]), Scripted(), max_iterations=1).run()
    assert not traj.converged and len(traj) == 1
    # q̇ = +e doubles e: ‖e_2‖ = 4 = 4·‖e_0‖ is at the bound (not beyond it), ‖e_3‖ = 8 is beyond.
    # Kills: `>` → `>=` on the divergence bound. The stop row and what observers see of it are complete.
    observer = Recorder()
    loop = _loop(Plant(E0), Scripted(law=1.0), divergence_factor=4.0, dt_s=0.5, observers=[observer])
    loop.controller.law = 2.0  # x ← x + 2e·0.5 = 2x
    traj = loop.run()
    assert traj.stop_reason == "diverged at iteration 3 (‖e‖ = 8)"
    # Kills: the stop row's k, time or e, or its outcome, wired to None
    assert traj["iteration"][-1] == 3 and traj["time"][-1] == 1.5 and traj["e_1"][-1] == 8.0
    assert observer.outcomes == [Outcome.CONTINUE] * 3 + [Outcome.STOPPED]


def test_a_streamed_arm_run_has_the_same_metrics_as_one_kept_in_memory():
    # Kills: the streamed summary built without the joint columns, the joints or the band (min_joint_margin
    # and band_iterations would go missing or differ).
    class Sink:
        def start(self, columns):
            pass

        def write(self, rows):
            pass

    def metrics(sink):
        plant = Plant(E0, J_cam=np.eye(N))
        traj = _loop(plant, Scripted(), band_rho=0.45, row_sink=sink, max_iterations=5).run()
        return traj, compute_metrics(traj)

    kept, kept_metrics = metrics(None)
    streamed, streamed_metrics = metrics(Sink())
    assert streamed.streamed_rows == len(kept) == 5
    # limits ±π, ρ = 0.45: the band is |q_i| > π − 0.9π = 0.314 rad; q_1 = 0.1 + 0.5^k: in it for k = 0, 1, 2
    assert kept_metrics["band_iterations"] == 3
    assert streamed_metrics == kept_metrics
