"""The plain-text table that ``jumper bench`` prints.

Ours runs on the engine (``wbc._core``); the rows labelled :data:`REFERENCE` are the same
controllers on the Python reference (``tests/reference``), the engine's unoptimized second
implementation kept for the tests (not something jumper runs on).
"""

from __future__ import annotations

REFERENCE = "Python reference (tests/reference)"


def table(r: dict) -> str:
    """A plain-text table of the results."""
    lines = []
    m = r["machine"]
    lines.append(f"machine: {m['cpu']}, {m['nproc']} cores, Python {m['python']}")
    lines.append("")
    lines.append("1. control step, push-off com-zmp (median µs per tick, same states)")
    for key, label in (("closed_form_step", "closed form Eq. 17"), ("qp_step", "QP (engine)")):
        st = r[key]
        lines.append(
            f"   {label:42s} {st['median']:8.1f}   IQR {st['iqr'][0]:.1f}-{st['iqr'][1]:.1f}"
        )
    lines.append(f"   {'QP / closed form':42s} {r['qp_over_closed_form']:8.2f}")
    lines.append(f"   {'QP, ' + REFERENCE:42s} {r['qp_python_step_us']:8.1f}")
    lines.append("   breakdown of the Python reference's tick (the engine's is one C++ call):")
    for k, v in r["qp_breakdown"].items():
        lines.append(f"     {k:40s} {v:8.1f}")
    lines.append(f"   max |qdd_QP - qdd_closed_form| = {r['max_abs_qdd_difference']:.1e} rad/s^2")
    lines.append("")
    lines.append("2. whole jump, com-zmp ideal (median wall time)")
    for name, run_ in r["sim"].items():  # qp-reference: the jump on the Python references
        lines.append(
            f"   {name:18s} wall {run_['wall_s']:7.3f} s  simulated {run_['simulated_s']:.3f} s  "
            f"x{run_['realtime_factor']:5.1f} real time  ({run_['status']})"
        )
    lines.append(f"   sim_realtime_factor (qp, 1 ms) = {r['sim_realtime_factor']:.1f}")
    lines.append(
        f"   limits_sim_realtime_factor (qp --limits, 1 ms) = {r['limits_sim_realtime_factor']:.1f}"
    )
    if "cli_simulate_s" in r:
        lines.append(
            f"   cli_simulate_s (jumper simulate, a new process, end to end) = "
            f"{r['cli_simulate_s']:.2f} s; --no-animation {r['cli_simulate_no_animation_s']:.2f}; "
            f"no figures, no animation {r['cli_simulate_files_only_s']:.2f}"
        )
    mj = r["peers"].get("mujoco", {"available": False, "how_to_install": "-"})
    if mj["available"]:
        lines.append(
            f"   MuJoCo {mj['version']}, the same body at 1 ms with a PD hold: "
            f"{mj['step_us']:.1f} us a step from Python (x{mj['realtime_factor']:.1f} real time), "
            f"{mj['rollout_step_us']:.1f} in its rollout (x{mj['rollout_realtime_factor']:.1f})"
        )
        lines.append(
            f"   ours / MuJoCo's real-time factor: {r['sim_realtime_factor_over_mujoco']:.2f} "
            f"(--limits {r['limits_sim_realtime_factor_over_mujoco']:.2f})"
        )
    else:
        lines.append(f"   MuJoCo not available: {mj['how_to_install']}")
    lines.append("")
    lines.append("3. peers: jumper URDF, toe contact, COM task, posture task (µs per step)")
    for name, p in r["peers"].items():
        if name == "mujoco":  # the bare body, above: not this problem
            continue
        if name == "jumper-python":
            name = "jumper, " + REFERENCE
        if p.get("available", True):
            line = f"   {name:42s} {p['step_us']:8.1f}   x{p['ratio_to_ours']:.2f} ours"
            if "limits_step_us" in p:
                line += f"   limits {p['limits_step_us']:8.1f}"
            lines.append(line)
        else:
            lines.append(f"   {name:42s} not available: {p['how_to_install']}")
    j = r["peers"]["jumper"]
    lines.append(
        f"   limits_qp_step_us (ours, engine) = {r['limits_qp_step_us']:.1f}"
        f"   ({j['limits_stage0_states']} of {j['limits_states']} states answered by stage 0)"
    )
    lines.append(
        f"   ours, efforts x {j['limits_binding_effort_scale']} (limits binding): "
        f"{j['limits_binding_step_us']:.1f}   "
        f"({j['limits_binding_stage0_states']} of {j['limits_states']} by stage 0)"
    )
    if "talos" in r:
        t = r["talos"]
        for label, what in (("", "seeded states"), ("run_", "the balance runs' states")):
            line = (
                f"   talos balance, {what}: talos_{label}step_us "
                f"{t['jumper'][f'talos_{label}step_us']:.1f}"
            )
            if f"talos_{label}step_us" in t["tsid"]:
                line += (
                    f", TSID {t['tsid'][f'talos_{label}step_us']:.1f} "
                    f"(x{t['tsid'][f'talos_{label}ratio_to_ours']:.2f} ours)"
                )
            else:
                line += ", TSID not available"
            lines.append(line)
    if "hqp_step_us" in r:
        lines.append(
            f"   strict priorities (four levels, engine), efforts x "
            f"{r['hqp_effort_scale']}: hqp_step_us {r['hqp_step_us']:.1f}, the weighted stack "
            f"{r['hqp_weighted_step_us']:.1f} (x{r['hqp_ratio']:.2f}; a limit binds at "
            f"{r['hqp_binding_states']} of {r['hqp_states']} states)"
        )
        lines.append(
            f"   strict priorities, {REFERENCE}: {r['hqp_reference_step_us']:.1f} (max |qdd "
            f"- engine's| {r['hqp_max_abs_qdd_difference_to_reference']:.1e})"
        )
    lines.append("")
    lines.append(f"4. scaling: COM + posture QP tick (median µs; engine, then {REFERENCE})")
    for s in r["scaling"]:
        lines.append(
            f"   {s['robot']:8s} nv {s['nv']:3d}   engine {s['qp_step_us']:8.1f}"
            f"   reference {s['python_step_us']:8.1f}"
        )
    lines.append("")
    b = r["qp_backends"]
    lines.append(
        f"5. QP backends: {b['problems']} landing QPs, nv {b['nv']}, {b['n_eq']} equalities"
    )
    for name, s in b["solvers"].items():
        if s.get("available", True):
            lines.append(
                f"   {name:28s} {s['solve_us']:8.1f} µs   same answer: {s['same_answer']} "
                f"(max diff {s['max_abs_diff_to_proxsuite']:.1e})"
            )
        else:
            lines.append(f"   {name:28s} not available: {s['how_to_install']}")
    return "\n".join(lines)
