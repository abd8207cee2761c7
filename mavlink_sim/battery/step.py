"""Advance a pack by one step under a load given in watts.

Over a step each cell behaves, to first order, like a Thevenin source: its terminal voltage at
the end of the step is ``v_free - z i`` for a current ``i`` held over the step, where ``v_free``
is where it would be with no load and ``z`` its step impedance (the bulk capacitor's
``dVb/dq * dt`` plus each R-C pair's ``R (1 - exp(-dt / RC))``). The step then:

1. splits each group's current among its connected cells so that their end-of-step terminal
   voltages are equal (they are wired together), which sends more current through the fuller and
   the less resistive cells, and none through a disconnected one;
2. solves the power balance for the pack current ``I``: with the pack's end voltage
   ``A - B I`` and its start voltage ``V0``, ``P = ((V0 + A - B I) / 2) (I - I_parasitic)``, a
   quadratic (the trapezoidal voltage over the step times the load's share of the current);
3. advances every cell exactly for that current (see ``cell``).

If the pack cannot deliver ``P`` at all (the quadratic has no root) it delivers its maximum
power instead; by then a cell is far below cut-off.
"""

from __future__ import annotations

import math

from mavlink_sim.battery.pack import PackState, evolve

_SECONDS_PER_HOUR = 3600.0


def step(state: PackState, *, power_w: float, dt_s: float) -> PackState:
    """The pack ``dt_s`` later, having fed ``power_w`` to the load (plus any parasitic draw)."""
    if not (math.isfinite(power_w) and power_w >= 0.0):
        raise ValueError(f"power_w must be a finite number >= 0, got {power_w!r}")
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    b = state.bank
    wiring = state.wiring
    n_series = state.spec.series_cells
    n_parallel = state.spec.parallel_cells
    qb, vcp, vcs = state.qb_c, state.vcp_v, state.vcs_v
    soc, cb, v_start, live = state.cell_soc, state.cell_cb_f, state.cell_terminal_v, wiring.live_f
    capacity, cb3x3, cb2x2, cb1 = b.capacity_c, b.cb3x3_f, b.cb2x2_f, b.cb1_f
    factor, rs = b.resistance_factor, b.rs_ohm
    rcp0, rcp1_empty, minus_exponent = b.rcp0_nominal_ohm, b.rcp1_at_empty_ohm, -b.rcp_exponent
    cp_rate = -dt_s / b.ccp_nominal_f
    e_cs = math.exp(-dt_s / b.tau_cs_s)
    cs_keep = 1.0 - e_cs
    self_g = 1.0 / b.rp_ohm
    exp = math.exp

    # Pass 1: each cell's step impedance z and unloaded end voltage v_free; group Thevenins.
    n = len(qb)
    z_all = [0.0] * n
    v_free_all = [0.0] * n
    e_cp_all = [0.0] * n
    z_cp_all = [0.0] * n
    rcp_nominal_all = [0.0] * n
    group_v_free = [0.0] * n_series
    group_z = [0.0] * n_series
    a_v = 0.0
    b_ohm = 0.0
    for g in range(n_series):
        g_sum = 0.0
        gv_sum = 0.0
        for k in range(g * n_parallel, (g + 1) * n_parallel):
            s = soc[k]
            c = cb[k]
            dcb_dsoc = (cb3x3[k] * s + cb2x2[k]) * s + cb1[k]
            dvb_dq = (1.0 - qb[k] * dcb_dsoc / (capacity[k] * c)) / c
            rcp_nominal = exp(minus_exponent * s) * rcp1_empty + rcp0
            e_cp = exp(cp_rate / rcp_nominal)
            cp_keep = 1.0 - e_cp
            z_cp = rcp_nominal * factor[k] * cp_keep
            z = dvb_dq * dt_s + z_cp + rs[k] * cs_keep
            v0 = v_start[k]
            v_free = v0 + vcp[k] * cp_keep + vcs[k] * cs_keep - v0 * self_g * z
            z_all[k] = z
            v_free_all[k] = v_free
            e_cp_all[k] = e_cp
            z_cp_all[k] = z_cp
            rcp_nominal_all[k] = rcp_nominal
            conductance = live[k] / z
            g_sum += conductance
            gv_sum += conductance * v_free
        if g_sum > 0.0:  # zero only for a bypassed group, which is out of the circuit
            group_z[g] = 1.0 / g_sum
            group_v_free[g] = gv_sum / g_sum
            a_v += group_v_free[g]
            b_ohm += group_z[g]

    # Power balance: P = ((V0 + A - B I) / 2) (I - I_parasitic), the low root.
    mid_v = 0.5 * (state.voltage_v + a_v)
    half_b = 0.5 * b_ohm
    parasitic = state.parasitic_a
    linear = mid_v + half_b * parasitic
    constant = mid_v * parasitic + power_w
    disc = linear * linear - 4.0 * half_b * constant
    if linear <= 0.0:
        current = parasitic  # a dead pack: nothing left to solve for
    elif disc <= 0.0:
        current = linear / (2.0 * half_b)  # beyond the pack's maximum power: deliver that
    else:
        current = 2.0 * constant / (linear + math.sqrt(disc))
    avg_v = mid_v - half_b * current

    # Pass 2: split each group's current so its cells end the step at one voltage; advance.
    temp = state.temp_k
    hcs_per_rs, hcp_per_factor, soc_offset = b.hcs_per_rs, b.hcp_per_factor, b.soc_offset_c
    cb3, cb2, cb0 = b.cb3_f, b.cb2_f, b.cb0_f
    # Temperature is forward Euler (time constant ~1600 s) with the constants folded.
    heat_gain = dt_s / b.heat_capacity_j_k
    temp_keep = 1.0 - heat_gain * b.ambient_transfer_w_k
    ambient_w = b.ambient_transfer_w_k * b.ambient_k
    qb_next = [0.0] * n
    vcp_next = [0.0] * n
    vcs_next = [0.0] * n
    temp_next = [0.0] * n
    soc_next = [0.0] * n
    cb_next = [0.0] * n
    terminal = [0.0] * n
    group_v_out = [0.0] * n_series
    min_live_v = math.inf
    pack_v = 0.0
    for g in range(n_series):
        group_v = group_v_free[g] - group_z[g] * current
        v_sum = 0.0
        for k in range(g * n_parallel, (g + 1) * n_parallel):
            i_cell = live[k] * (v_free_all[k] - group_v) / z_all[k] + v_start[k] * self_g
            q = qb[k] - i_cell * dt_s
            if q < 0.0:
                q = 0.0
            a = vcp[k]
            c = vcs[k]
            a_next = a * e_cp_all[k] + i_cell * z_cp_all[k]
            c_next = c * e_cs + i_cell * rs[k] * cs_keep
            heat_w = c * c * hcs_per_rs[k] + a * a * hcp_per_factor[k] / rcp_nominal_all[k]
            temp_next[k] = temp[k] * temp_keep + (heat_w + ambient_w) * heat_gain
            s = (q + soc_offset[k]) / capacity[k]
            cap_f = ((cb3[k] * s + cb2[k]) * s + cb1[k]) * s + cb0[k]
            v = q / cap_f - a_next - c_next
            qb_next[k] = q
            vcp_next[k] = a_next
            vcs_next[k] = c_next
            soc_next[k] = s
            cb_next[k] = cap_f
            terminal[k] = v
            if live[k]:
                v_sum += v
                if v < min_live_v:
                    min_live_v = v
        count = wiring.live_count[g]
        if count:
            group_v_out[g] = v_sum / count
            pack_v += group_v_out[g]

    load_current = current - parasitic
    measured = current if state.parasitic_sensed else load_current
    hours = dt_s / _SECONDS_PER_HOUR
    return evolve(
        state,
        time_s=state.time_s + dt_s,
        qb_c=tuple(qb_next),
        vcp_v=tuple(vcp_next),
        vcs_v=tuple(vcs_next),
        temp_k=tuple(temp_next),
        cell_soc=tuple(soc_next),
        cell_cb_f=tuple(cb_next),
        cell_terminal_v=tuple(terminal),
        cell_voltages_v=tuple(group_v_out),
        voltage_v=pack_v,
        current_a=current,
        measured_current_a=measured,
        power_w=max(avg_v * load_current, 0.0),
        energy_drawn_wh=state.energy_drawn_wh + avg_v * current * hours,
        charge_drawn_ah=state.charge_drawn_ah + current * hours,
        measured_charge_drawn_ah=state.measured_charge_drawn_ah + measured * hours,
        at_cutoff=state.at_cutoff or (current > 0.0 and min_live_v < b.cutoff_v),
    )
