"""The 3-D tasks and contacts on talos: rows against finite differences of Pinocchio, the PD
error on the Lie group, the sole's wrench cone against four corner forces, the contact QP's
answer against Pinocchio's floating-base dynamics (RNEA with fext, constrained dynamics)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

import wbc
from sim.humanoid import balance_controller, load_humanoid

pytestmark = pytest.mark.skipif(
    not wbc.compiled_available(), reason=f"wbc._core not built: {wbc.compiled_import_error()}"
)

H = 1e-4  # the finite differences' step [s]


@pytest.fixture(scope="module")
def talos():
    return load_humanoid("talos")


def random_state(h, rng, scale=0.3):
    model = h.model
    q = pin.integrate(model, h.q0, scale * rng.standard_normal(model.nv))
    v = scale * rng.standard_normal(model.nv)
    a = rng.standard_normal(model.nv)
    return q, v, a


def along(model, q, v, a, t):
    """The configuration and velocity at t on the curve q ⊕ (t v + t²/2 a), velocity v + t a.

    Its body velocity differs from v + t a by c t² + O(t³), the same at ±t: the central
    differences below keep their O(h²) error.
    """
    return pin.integrate(model, q, t * v + 0.5 * t * t * a), v + t * a


def frame_kinematics(model, data, fid, q, v):
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacement(model, data, fid)
    return data.oMf[fid].copy(), pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)


@pytest.mark.parametrize("mode", ["position", "orientation", "pose"])
def test_frame_task_rows_are_the_frames_acceleration_by_finite_differences(talos, mode):
    """A q̈ - b at zero gains is the frame's acceleration: central differences of Pinocchio's
    placement (position: p̈), of its world angular velocity (orientation: ω̇) and of its LOCAL
    spatial velocity (pose), along a curve with that q̈."""
    model, data = talos.model, talos.model.createData()
    frame = "left_sole_link"
    fid = model.getFrameId(frame)
    task = wbc.FrameTask(frame, mode=mode, kp=0.0, kd=0.0)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, v, a = random_state(talos, rng)
        state = wbc.RobotState(model).update(q, v)
        A, b = task.rows(state)
        got = A @ a - b
        (Mp, Vp), (M0, _), (Mm, Vm) = (
            frame_kinematics(model, data, fid, *along(model, q, v, a, t)) for t in (H, 0.0, -H)
        )
        if mode == "position":
            fd = (Mp.translation - 2 * M0.translation + Mm.translation) / H**2
        elif mode == "orientation":
            fd = (Vp.angular - Vm.angular) / (2 * H)
        else:
            pin.forwardKinematics(model, data, *along(model, q, v, a, H))
            vp = pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector
            pin.forwardKinematics(model, data, *along(model, q, v, a, -H))
            vm = pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector
            fd = (vp - vm) / (2 * H)
        np.testing.assert_allclose(got, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_angular_momentum_rows_are_its_rate_by_finite_differences(talos):
    """A q̈ - b at zero gain is L̇ about the COM: central differences of Pinocchio's h_G."""
    model, data = talos.model, talos.model.createData()
    task = wbc.AngularMomentumTask(kp=0.0)
    rng = np.random.default_rng(4)
    for _ in range(3):
        q, v, a = random_state(talos, rng)
        A, b = task.rows(wbc.RobotState(model).update(q, v))
        L = []
        for t in (H, -H):
            qt, vt = along(model, q, v, a, t)
            L.append(pin.computeCentroidalMomentum(model, data, qt, vt).angular.copy())
        fd = (L[0] - L[1]) / (2 * H)
        np.testing.assert_allclose(A @ a - b, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize("axes", ["xyz", "zx", "y"])
def test_com_task_rows_are_the_coms_acceleration_by_finite_differences(talos, axes):
    """``ComTask`` on any axes of talos (free-flyer): A q̈ - b at zero gains is the COM's
    acceleration, central second differences of Pinocchio's COM along a curve with that q̈; A
    is the COM Jacobian's rows, their differences of the COM along q ⊕ h e_j."""
    model, data = talos.model, talos.model.createData()
    rows = ["xyz".index(a) for a in axes]
    task = wbc.ComTask(axes)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, v, a = random_state(talos, rng)
        A, b = task.rows(wbc.RobotState(model).update(q, v))
        assert A.shape == (len(axes), model.nv) and b.shape == (len(axes),)
        c = [pin.centerOfMass(model, data, along(model, q, v, a, t)[0]).copy() for t in (H, 0, -H)]
        fd = (c[0] - 2 * c[1] + c[2])[rows] / H**2
        np.testing.assert_allclose(A @ a - b, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))
        step = np.eye(model.nv) * H
        jac = np.column_stack(
            [
                pin.centerOfMass(model, data, pin.integrate(model, q, e))
                - pin.centerOfMass(model, data, pin.integrate(model, q, -e))
                for e in step
            ]
        ) / (2 * H)
        np.testing.assert_allclose(A, jac[rows], atol=1e-6)


def test_com_task_on_several_axes_is_its_single_axis_tasks_to_the_bit(talos):
    """``ComTask("xyz", ...)`` with references per axis and shared gains has exactly the rows of
    the three one-axis tasks stacked, and their PD law (``desired_acceleration``)."""
    model = talos.model
    rng = np.random.default_rng(6)
    q, v, _ = random_state(talos, rng)
    state = wbc.RobotState(model).update(q, v)
    acc, pos, vel = rng.normal(size=(3, 3))
    both = wbc.ComTask("zx", acc[[2, 0]], pos[[2, 0]], vel[[2, 0]], kp=30.0, kd=7.0)
    three = wbc.ComTask("xyz", kp=30.0, kd=7.0)
    three.set_reference(acc, pos, vel)
    singles = [wbc.ComTask(a, acc[i], pos[i], vel[i], kp=30.0, kd=7.0) for i, a in enumerate("xyz")]
    A1 = np.vstack([t.rows(state).A for t in singles])
    b1 = np.concatenate([t.rows(state).b for t in singles])
    A3, b3 = three.rows(state)
    assert np.array_equal(A3, A1) and np.array_equal(b3, b1)
    A2, b2 = both.rows(state)
    assert np.array_equal(A2, A1[[2, 0]]) and np.array_equal(b2, b1[[2, 0]])
    assert three.name == "com_xyz" and three.dim == 3 and both.axis == "zx"
    np.testing.assert_array_equal(three.acceleration, acc)
    want = [t.desired_acceleration(state) for t in singles]
    np.testing.assert_array_equal(three.desired_acceleration(state), want)
    # a controller takes it as it takes the three: the same answer
    qp3 = wbc.QPController(model, [three], damping=1e-3)
    qps = wbc.QPController(model, singles, damping=1e-3)
    np.testing.assert_allclose(qp3.solve(q, v).qdd, qps.solve(q, v).qdd, rtol=0, atol=1e-12)
    three.acceleration = 0.5  # a number: the same on each axis
    np.testing.assert_array_equal(three.acceleration, [0.5, 0.5, 0.5])


@pytest.mark.parametrize(
    ("make", "label"),
    [
        (lambda: wbc.ComTask("xx"), "axis"),
        (lambda: wbc.ComTask(""), "axis"),
        (lambda: wbc.ComTask("xw"), "axis"),
        (lambda: wbc.ComTask("xy", acceleration=[1.0, 2.0, 3.0]), r"com_xy reference acceleration"),
        (lambda: wbc.ComTask("xy", position=[1.0, math.nan]), r"position\[1\] = nan"),
        (lambda: wbc.ComTask("xyz", velocity="fast"), "com_xyz reference velocity"),
        (lambda: wbc.ComTask("z", acceleration=[1.0]), "com_z reference acceleration"),
    ],
)
def test_bad_com_task_references_are_named_errors(make, label):
    with pytest.raises(wbc.InvalidInput, match=label):
        make()


def test_a_com_tasks_values_replaced_by_a_list_are_named_at_the_tick(talos):
    """The engine reads a COM task's references from its one float64 array; another object
    put in its place is named, with the array it must be, when a tick reads it."""
    com = wbc.ComTask("xyz", position=[0.0, 0.0, 0.8], kp=100.0, kd=20.0)
    qp = wbc.QPController(talos.model, [wbc.TaskEntry(com, hard=False, weight=1.0)], damping=1e-3)
    v = np.zeros(talos.model.nv)
    qp.solve(talos.q0, v)
    com._values = [1.0, 2.0]
    with pytest.raises(wbc.InvalidInput, match=r"values of task 'com_xyz'.*a float64 array of 9"):
        qp.solve(talos.q0, v)


def test_frame_task_gains_and_axes_follow_the_pd_law(talos):
    """With gains, b moves by the PD law's terms; the axes keep those rows of the full task."""
    model = talos.model
    rng = np.random.default_rng(5)
    q, v, _ = random_state(talos, rng)
    state = wbc.RobotState(model).update(q, v)
    free = wbc.FrameTask("right_sole_link", mode="position", kp=0.0, kd=0.0)
    pd = wbc.FrameTask("right_sole_link", mode="position", kp=50.0, kd=7.0)
    target = np.array([0.1, -0.2, 0.05])
    for t in (free, pd):
        t.set_reference(target, velocity=[0.1, 0.0, -0.1, 0.0, 0.0, 0.0])
    A0, b0 = free.rows(state)
    A1, b1 = pd.rows(state)
    M, V = frame_kinematics(model, model.createData(), model.getFrameId("right_sole_link"), q, v)
    expected = 50.0 * (target - M.translation) + 7.0 * (np.array([0.1, 0.0, -0.1]) - V.linear)
    np.testing.assert_allclose(A1, A0)
    np.testing.assert_allclose(b1 - b0, expected, atol=1e-10)
    xz = wbc.FrameTask("right_sole_link", mode="position", axes="xz", kp=50.0, kd=7.0)
    xz.set_reference(target, velocity=[0.1, 0.0, -0.1, 0.0, 0.0, 0.0])
    A2, b2 = xz.rows(state)
    np.testing.assert_array_equal(A2, A1[[0, 2]])
    np.testing.assert_allclose(b2, b1[[0, 2]], atol=1e-12)


@pytest.mark.parametrize("angle", [0.3, 1.2, 2.5])
def test_pose_error_of_a_known_rotation_is_its_log(talos, angle):
    """M = M_ref exp(ξ): the task's error is ξ, and at rest its b is -kp ξ (the engine's log6)."""
    model = talos.model
    q = talos.q0
    state = wbc.RobotState(model).update(q, np.zeros(model.nv))
    task = wbc.FrameTask("left_sole_link", mode="pose", kp=20.0, kd=0.0)
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    xi = np.concatenate([[0.05, -0.02, 0.1], angle * axis])
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    M = data.oMf[model.getFrameId("left_sole_link")]
    task.set_reference(M * pin.exp6(pin.Motion(xi)).inverse())
    np.testing.assert_allclose(task.error(state), xi, atol=1e-12)
    _, b = task.rows(state)  # at v = 0 the drift is 0: b = -kp ξ
    np.testing.assert_allclose(b, -20.0 * xi, atol=1e-10)
    rot = wbc.FrameTask("left_sole_link", mode="orientation", kp=20.0, kd=0.0)
    rot.set_reference(M.rotation @ pin.exp3(angle * axis).T)  # R R_refᵀ = M exp(θa) Mᵀ...
    world = M.rotation @ (angle * axis)  # ... whose log is the axis in world axes
    np.testing.assert_allclose(rot.error(state), world, atol=1e-12)
    np.testing.assert_allclose(rot.rows(state)[1], -20.0 * world, atol=1e-10)


def corner_wrench(sole, forces):
    """The wrench at the sole's centre (its axes) of forces (4, 3) at its corners."""
    w = np.zeros(6)
    for p, f in zip(sole.corners(), forces, strict=True):
        w[:3] += f
        w[3:] += np.cross(p, f)
    return w


def test_surface_wrench_cone_is_the_wrenches_of_four_corner_forces():
    """Sound: four corner forces inside the pyramid give a wrench every row admits. Complete:
    a wrench the rows admit is four such corner forces (an LP finds them), and one outside a
    row is none (the LP is infeasible)."""
    sole = wbc.SurfaceContact("s", 0.2, 0.1)
    limit = wbc.SurfaceWrenchLimit(sole, mu=0.7)
    W, lower = limit.matrix()
    m = 0.7 / math.sqrt(2.0)
    rng = np.random.default_rng(6)
    for _ in range(200):
        fz = rng.uniform(0.0, 100.0, 4)
        ft = rng.uniform(-1.0, 1.0, (4, 2)) * m * fz[:, None]
        w = corner_wrench(sole, np.column_stack([ft, fz]))
        assert (W @ w >= lower - 1e-9).all()
    # the LP: corner forces (12) with A_eq f = w and the pyramid's rows on each
    A_eq = np.zeros((6, 12))
    for i, p in enumerate(sole.corners()):
        A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i : 3 * i + 3] = pin.skew(p)
    A_ub = np.zeros((16, 12))
    for i in range(4):
        for k, (row, sign) in enumerate(((0, 1), (0, -1), (1, 1), (1, -1))):
            A_ub[4 * i + k, 3 * i + row] = sign
            A_ub[4 * i + k, 3 * i + 2] = -m
    inside = outside = 0
    for _ in range(300):
        fz = rng.uniform(1.0, 100.0)  # tangents, CoP and yaw around the cone's size
        w = rng.uniform(-1.0, 1.0, 6) * fz * np.array([0.6, 0.6, 0.0, 0.06, 0.12, 0.05])
        w[2] = fz
        admitted = bool((W @ w >= lower - 1e-12).all())
        lp = linprog(
            np.zeros(12), A_ub=A_ub, b_ub=np.zeros(16), A_eq=A_eq, b_eq=w, bounds=(None, None)
        )
        margin = (W @ w - lower).min() / w[2]
        if abs(margin) < 1e-6:  # on a facet: either answer is rounding
            continue
        assert lp.status == (0 if admitted else 2), (w, margin)
        inside += admitted
        outside += not admitted
    assert inside > 20 and outside > 20


def fext_of(model, contacts, forces):
    """Each sole's wrench (its axes, at its frame) as an external force on its parent joint."""
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for c in contacts:
        frame = model.frames[model.getFrameId(c.frame)]
        fext[frame.parentJoint] += frame.placement.act(pin.Force(forces[c.name]))
    return fext


def test_contact_qp_answer_satisfies_the_floating_base_dynamics(talos):
    """RNEA with the QP's forces as fext returns its torques on the joints and 0 on the base;
    Pinocchio's constrained dynamics with those torques returns its q̈ and its forces."""
    model = talos.model
    ctrl, _ = balance_controller(talos)
    data = model.createData()
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(6):
        q = pin.integrate(model, talos.q0, 0.02 * rng.standard_normal(model.nv))
        v = 0.2 * rng.standard_normal(model.nv)
        r = ctrl.solve(q, v)
        tau = pin.rnea(model, data, q, v, r.qdd, fext_of(model, ctrl.contacts, r.forces))
        scale = np.abs(tau).max()
        np.testing.assert_allclose(tau[:6], 0.0, atol=1e-9 * scale)
        np.testing.assert_allclose(tau[6:], r.tau[6:], atol=1e-9 * scale)
        # constrained dynamics: two 6-D contacts at the soles where they are now, no corrector
        pin.framesForwardKinematics(model, data, q)
        cms, cds = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
        for c in ctrl.contacts:
            fid = model.getFrameId(c.frame)
            f = model.frames[fid]
            cms.append(
                pin.RigidConstraintModel(
                    pin.ContactType.CONTACT_6D,
                    model,
                    f.parentJoint,
                    f.placement,
                    0,
                    data.oMf[fid],
                    pin.LOCAL,
                )
            )
            cds.append(cms[-1].createData())
        pin.initConstraintDynamics(model, data, cms, cds)
        prox = pin.ProximalSettings(1e-14, 1e-12, 20)
        a = pin.constraintDynamics(model, data, q, v, r.tau, cms, cds, prox)
        np.testing.assert_allclose(a, r.qdd, atol=1e-8 * max(1.0, np.abs(a).max()))
        for c, cd in zip(ctrl.contacts, cds, strict=True):
            f = cd.contact_force.vector
            np.testing.assert_allclose(r.forces[c.name], f, atol=1e-8 * np.abs(f).max())
        checked += 1
    assert checked == 6


def test_three_d_point_contacts_hold_their_points_and_balance_the_weight(talos):
    """Four 3-D point contacts at a sole's corners (f ∈ R³ each): the answer's forces and q̈
    satisfy RNEA with fext, and each point's acceleration (Pinocchio, from q̈) is zero."""
    model = talos.model
    for side in ("left", "right"):
        sole = model.getFrameId(f"{side}_sole_link")
        f = model.frames[sole]
        for k, (x, y) in enumerate(((0.1, 0.05), (-0.1, 0.05), (-0.1, -0.05), (0.1, -0.05))):
            name = f"{side}_corner_{k}"
            if not model.existFrame(name):
                placement = f.placement * pin.SE3(np.eye(3), np.array([x, y, 0.0]))
                model.addFrame(
                    pin.Frame(name, f.parentJoint, sole, placement, pin.FrameType.OP_FRAME)
                )
    names = [f"{s}_corner_{k}" for s in ("left", "right") for k in range(4)]
    contacts = [wbc.PointContact(n, axes="xyz") for n in names]
    data = model.createData()
    com = pin.centerOfMass(model, data, talos.q0)
    tasks = [wbc.ComTask(a, position=float(com[i]), kp=10.0, kd=5.0) for i, a in enumerate("xyz")]
    limits = [wbc.NormalForceLimit(n) for n in names] + [wbc.FrictionLimit(n, 0.7) for n in names]
    joints = talos.actuated_joints()
    ref = {n: float(talos.q0[model.joints[model.getJointId(n)].idx_q]) for n in joints}
    ctrl = wbc.ContactQPController(
        model,
        contacts,
        tasks,
        [wbc.PostureTask(ref, kp=10.0, kd=6.0)],
        limits=limits,
        force_regularization=1e-6,
    )
    r = ctrl.solve(talos.q0, np.zeros(model.nv))
    assert all(r.forces[n].shape == (3,) for n in names)
    total = sum(r.forces[n][2] for n in names)
    assert total == pytest.approx(talos.weight, rel=1e-6)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for n in names:
        fr = model.frames[model.getFrameId(n)]
        R = fr.placement.rotation  # the force is in world axes: at q0 the sole is level
        pin.framesForwardKinematics(model, data, talos.q0)
        Rw = data.oMf[model.getFrameId(n)].rotation
        local = pin.Force(Rw.T @ r.forces[n], np.zeros(3))
        fext[fr.parentJoint] += pin.SE3(R, fr.placement.translation).act(local)
    tau = pin.rnea(model, data, talos.q0, np.zeros(model.nv), r.qdd, fext)
    np.testing.assert_allclose(tau[:6], 0.0, atol=1e-9 * talos.weight)
    np.testing.assert_allclose(tau[6:], r.tau[6:], atol=1e-9 * talos.weight)
    pin.forwardKinematics(model, data, talos.q0, np.zeros(model.nv), r.qdd)
    for n in names:
        fid = model.getFrameId(n)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(acc.linear, 0.0, atol=1e-9)


@pytest.mark.parametrize(
    ("make", "label"),
    [
        (lambda: wbc.SurfaceContact("left_sole_link", 0.0, 0.1), "sole length"),
        (lambda: wbc.SurfaceContact("left_sole_link", 0.2, -0.1), "sole width"),
        (lambda: wbc.SurfaceContact("left_sole_link", math.nan, 0.1), "sole length"),
        (lambda: wbc.SurfaceWrenchLimit(wbc.SurfaceContact("s", 0.2, 0.1), mu=0.0), "mu"),
        (lambda: wbc.SurfaceWrenchLimit(wbc.SurfaceContact("s", 0.2, 0.1), mu=-1.0), "mu"),
        (lambda: wbc.SurfaceWrenchLimit("left", mu=0.7), "contact"),
        (lambda: wbc.FrameTask("base_link", mode="twist"), "mode"),
        (lambda: wbc.FrameTask("base_link", mode="position", axes="xw"), "axes"),
        (lambda: wbc.AngularMomentumTask(axes="q"), "axes"),
        (lambda: wbc.PointContact("left_sole_link", axes="xy"), "axes"),
        (lambda: wbc.PointContact("left_sole_link", axes="xyz", moment=True), "moment"),
        (lambda: load_humanoid("atlas"), "humanoid"),
        (lambda: wbc.PostureTask(np.zeros(3)), "from_configuration"),
    ],
)
def test_bad_humanoid_arguments_are_named_errors(make, label):
    with pytest.raises(wbc.InvalidInput, match=label):
        make()


def test_a_frame_or_contact_the_robot_lacks_is_a_named_error(talos):
    model = talos.model
    with pytest.raises(wbc.InvalidInput, match="frame.*no_such_frame"):
        wbc.QPController(model, [wbc.FrameTask("no_such_frame", mode="position")])
    with pytest.raises(wbc.InvalidInput, match="contact frame.*no_sole"):
        wbc.ContactQPController(
            model, [wbc.SurfaceContact("no_sole", 0.2, 0.1)], [wbc.ComTask("z")]
        )
    with pytest.raises(wbc.InvalidInput, match="reference"):
        wbc.FrameTask("base_link").set_reference(np.eye(4))
    with pytest.raises(wbc.InvalidInput, match="rotation"):
        wbc.FrameTask("base_link", mode="orientation").set_reference(2.0 * np.eye(3))


def test_posture_from_a_configuration_array_holds_every_one_dof_joint(talos):
    model = talos.model
    task = wbc.PostureTask.from_configuration(model, talos.q0, kp=4.0)
    assert task.joints == tuple(talos.actuated_joints())  # the free-flyer left out
    knee = model.joints[model.getJointId("leg_left_4_joint")].idx_q
    assert task.reference["leg_left_4_joint"] == talos.q0[knee]
    with pytest.raises(wbc.InvalidInput, match="nq = 39"):
        wbc.PostureTask.from_configuration(model, talos.q0[:10])
    with pytest.raises(wbc.InvalidInput, match="1-DoF joint"):
        wbc.PostureTask.from_configuration(model, talos.q0, joints=["root_joint"])


def test_line_wrench_cone_is_the_wrenches_of_its_two_end_forces():
    """A line (width 0, no τ_x): the limit's 11 rows are exactly the wrenches (f, τ_y, τ_z) of
    two end-point forces inside their pyramids (an LP decides, as for the sole)."""
    line = wbc.LineContact("s", 0.2)
    W, lower = wbc.SurfaceWrenchLimit(line, mu=0.7).matrix()
    assert W.shape == (11, 5)
    m = 0.7 / math.sqrt(2.0)
    ends = line.corners()
    A_eq = np.zeros((5, 6))  # the wrench's (f, τ_y, τ_z) of the two forces
    for i, p in enumerate(ends):
        A_eq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i : 3 * i + 3] = pin.skew(p)[[1, 2]]
    A_ub = np.zeros((8, 6))
    for i in range(2):
        for k, (row, sign) in enumerate(((0, 1), (0, -1), (1, 1), (1, -1))):
            A_ub[4 * i + k, 3 * i + row] = sign
            A_ub[4 * i + k, 3 * i + 2] = -m
    rng = np.random.default_rng(8)
    inside = outside = 0
    for _ in range(300):
        fz = rng.uniform(1.0, 100.0)
        w = rng.uniform(-1.0, 1.0, 5) * fz * np.array([0.6, 0.6, 0.0, 0.12, 0.05])
        w[2] = fz
        admitted = bool((W @ w >= lower - 1e-12).all())
        if abs((W @ w - lower).min() / fz) < 1e-6:
            continue
        lp = linprog(
            np.zeros(6), A_ub=A_ub, b_ub=np.zeros(8), A_eq=A_eq, b_eq=w, bounds=(None, None)
        )
        assert lp.status == (0 if admitted else 2), w
        inside += admitted
        outside += not admitted
    assert inside > 20 and outside > 20


def test_line_contacts_carry_talos_on_its_soles_edges(talos):
    """A line contact along each sole's centre line: the QP's answer satisfies RNEA with fext
    (no moment about the line), and each line's held rows have zero acceleration."""
    model = talos.model
    contacts = [wbc.LineContact(f"{s}_sole_link", 0.2, name=s) for s in ("left", "right")]
    data = model.createData()
    com = pin.centerOfMass(model, data, talos.q0)
    tasks = [wbc.ComTask(a, position=float(com[i]), kp=10.0, kd=5.0) for i, a in enumerate("xyz")]
    posture = wbc.PostureTask.from_configuration(model, talos.q0, kp=10.0, kd=6.0)
    limits = [wbc.SurfaceWrenchLimit(c, mu=0.7) for c in contacts]
    ctrl = wbc.ContactQPController(
        model, contacts, tasks, [posture], limits=limits, force_regularization=1e-6
    )
    r = ctrl.solve(talos.q0, np.zeros(model.nv))
    assert all(r.forces[c.name].shape == (5,) for c in contacts)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for c in contacts:
        f = model.frames[model.getFrameId(c.frame)]
        fx, fy, fz, ty, tz = r.forces[c.name]
        wrench = pin.Force(np.array([fx, fy, fz]), np.array([0.0, ty, tz]))
        fext[f.parentJoint] += f.placement.act(wrench)
    tau = pin.rnea(model, data, talos.q0, np.zeros(model.nv), r.qdd, fext)
    np.testing.assert_allclose(tau[:6], 0.0, atol=1e-9 * talos.weight)
    np.testing.assert_allclose(tau[6:], r.tau[6:], atol=1e-9 * talos.weight)
    pin.forwardKinematics(model, data, talos.q0, np.zeros(model.nv), r.qdd)
    for c in contacts:
        acc = pin.getFrameAcceleration(model, data, model.getFrameId(c.frame), pin.LOCAL)
        np.testing.assert_allclose(acc.vector[[0, 1, 2, 4, 5]], 0.0, atol=1e-9)


def test_joint_task_tracks_its_trajectory_law(talos):
    """b = q̈_ref + kp (q_ref - q) + kd (q̇_ref - q̇) per joint; A selects the joints; a time
    function sets the reference."""
    model = talos.model
    rng = np.random.default_rng(9)
    q, v, _ = random_state(talos, rng)
    state = wbc.RobotState(model).update(q, v)
    joints = ["leg_left_4_joint", "arm_right_2_joint"]
    task = wbc.JointTask(dict.fromkeys(joints, 0.3), kp=40.0, kd=9.0)
    task.follow(
        lambda t: (
            {j: 0.3 + t for j in joints},
            {j: 1.0 for j in joints},
            {j: -2.0 * t for j in joints},
        )
    )
    task.at_time(0.5)
    A, b = task.rows(state)
    for k, j in enumerate(joints):
        joint = model.joints[model.getJointId(j)]
        expected = -1.0 + 40.0 * (0.8 - q[joint.idx_q]) + 9.0 * (1.0 - v[joint.idx_v])
        assert b[k] == pytest.approx(expected, abs=1e-12)
        assert A[k, joint.idx_v] == 1.0 and np.abs(A[k]).sum() == 1.0
    with pytest.raises(wbc.InvalidInput, match="1-DoF joint"):
        wbc.QPController(model, [wbc.JointTask({"root_joint": 0.0})])
    with pytest.raises(wbc.InvalidInput, match="reference"):
        task.set_reference({"leg_left_4_joint": 0.1})  # a joint missing


@pytest.mark.parametrize("direction", ["out", "in"])
def test_a_ramped_contact_changes_its_force_without_a_jump(talos, direction):
    """The right sole's normal force ramped out (or in) over 0.5 s: at each time it is within
    s(t) times the weight, it never moves by more than the ramp's slope allows between two
    ticks, it ends at 0 (out) or free (in); the ramp's rows read no state (the engine does not
    update the Python state for them)."""
    ramp = wbc.ForceRampLimit("right", 0.5, talos.weight, direction=direction, start=0.1)
    ctrl, _ = balance_controller(talos, min_normal=0.0, limits=(ramp,))
    assert ctrl._backend._stack.on_update is None
    dt = 0.01
    q, v = talos.q0, np.zeros(talos.model.nv)
    previous = None
    for t in np.arange(0.0, 0.7, dt):
        ramp.at_time(float(t))
        r = ctrl.solve(q, v)
        fz = r.forces["right"][2]
        assert fz <= ramp.scale(t) * talos.weight + 1e-9 * talos.weight
        if previous is not None:  # a ramp, not a jump: the slope's share of a tick at most
            assert abs(fz - previous) <= talos.weight * dt / 0.5 * (1 + 1e-6) + 1e-9
        previous = fz
    if direction == "out":
        assert previous <= 1e-9 * talos.weight
        assert r.forces["left"][2] == pytest.approx(talos.weight, rel=0.05)
    else:
        assert previous == pytest.approx(talos.weight / 2, rel=0.05)  # back to its share
    with pytest.raises(wbc.InvalidInput, match="ramp direction"):
        wbc.ForceRampLimit("right", 0.5, 100.0, direction="sideways")
    with pytest.raises(wbc.InvalidInput, match="ramp duration"):
        wbc.ForceRampLimit("right", 0.0, 100.0)
