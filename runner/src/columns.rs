//! The columns a run records besides the trace's fixed ones ([`crate::cosim::COLUMNS`]):
//! one table, each column in a group that a predicate on the run switches on, and their
//! reads from the two instances, batched per simulator and type.

use crate::error::Result;
use crate::sim::{Sim, VarType};
use crate::system::Simulator;

/// Which runs record a group of [`EXTRA_COLUMNS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    /// Runs of an envelope scenario (one with an `[expect]`): the end stops, the saturations,
    /// the planner's outputs; the `*_applied` columns are the plant's torque inputs over the
    /// step (after a `torque_delay_steps` delay), read back from the plant.
    Envelope,
    /// Runs whose `[expect]` checks faults ([`crate::faults::checks_faults`]): the
    /// controller's supervision outputs, codes as numbers.
    Fault,
    /// Envelope runs whose controller's standstill drives the plant's brakes
    /// (`standstill_enabled`).
    Standstill,
    /// Runs of a hoisting scenario (the plant's `hoist` on): the rope length, the load height,
    /// the hoist torque the plant applies, the load mass and its load-cell reading, the rope
    /// force and the hoist's flags; the controller's reference rope length and its hoist flags.
    Hoist,
}

/// What decides a run's extra columns.
#[derive(Clone, Copy, Debug, Default)]
pub struct Recording {
    /// The scenario has an `[expect]`.
    pub expect: bool,
    /// Its `[expect]` checks faults.
    pub faults: bool,
    /// The controller's standstill is enabled.
    pub standstill: bool,
    /// The plant hoists.
    pub hoist: bool,
}

impl Group {
    /// Whether a run records this group.
    pub fn recorded(self, run: &Recording) -> bool {
        match self {
            Group::Envelope => run.expect,
            Group::Fault => run.faults,
            Group::Standstill => run.expect && run.standstill,
            Group::Hoist => run.hoist,
        }
    }
}

/// A column recorded besides [`crate::cosim::COLUMNS`]: its group, its name in the trace and the variable
/// of the simulator it reads (Booleans as 0/1, Integers as numbers).
#[derive(Clone, Copy, Debug)]
pub struct ExtraColumn {
    pub group: Group,
    pub name: &'static str,
    pub simulator: Simulator,
    pub variable: &'static str,
}

const fn column(group: Group, name: &'static str, simulator: Simulator, variable: &'static str) -> ExtraColumn {
    ExtraColumn { group, name, simulator, variable }
}

/// Every column a run may record besides [`crate::cosim::COLUMNS`], after them, in this order, group by
/// group ([`Group::recorded`] picks the groups). A column whose variable the loaded FMU does
/// not declare is left out of the trace (and a check that needs it fails, naming it), so a
/// new output is wired by adding its line to its group here.
pub const EXTRA_COLUMNS: &[ExtraColumn] = {
    use Group::*;
    use Simulator::{Controller as C, Plant as P};
    &[
        column(Envelope, "end_stop_T", P, "end_stop_T"),
        column(Envelope, "end_stop_C", P, "end_stop_C"),
        column(Envelope, "saturated_T", C, "saturated_T"),
        column(Envelope, "saturated_C", C, "saturated_C"),
        column(Envelope, "target_limited", C, "target_limited"),
        column(Envelope, "planned_duration_y", C, "planned_duration_y"),
        column(Envelope, "planned_duration_phi", C, "planned_duration_phi"),
        column(Envelope, "recovering", C, "recovering"),
        column(Envelope, "tau_MT_applied", P, "tau_MT"),
        column(Envelope, "tau_MC_applied", P, "tau_MC"),
        column(Fault, "safe_stop", C, "safe_stop"),
        column(Fault, "fault_holding", C, "fault_holding"),
        column(Fault, "fault_y_T", C, "fault_y_T"),
        column(Fault, "fault_phi_R", C, "fault_phi_R"),
        column(Fault, "fault_b_C", C, "fault_b_C"),
        column(Fault, "fault_phi_L", C, "fault_phi_L"),
        column(Fault, "fault_v_T", C, "fault_v_T"),
        column(Fault, "fault_omega_R", C, "fault_omega_R"),
        column(Fault, "fault_v_C", C, "fault_v_C"),
        column(Fault, "fault_omega_L", C, "fault_omega_L"),
        column(Fault, "fault_m_L", C, "fault_m_L"),
        column(Standstill, "brake_closed_T", P, "brake_closed_T"),
        column(Standstill, "brake_closed_C", P, "brake_closed_C"),
        column(Standstill, "stuck_T", P, "stuck_T"),
        column(Standstill, "stuck_C", P, "stuck_C"),
        column(Standstill, "standstill", C, "standstill"),
        column(Standstill, "brake_slip", C, "brake_slip"),
        column(Standstill, "F_load", P, "F_load"),
        column(Hoist, "l_R", P, "l_R"),
        column(Hoist, "z_L", P, "z_L"),
        column(Hoist, "tau_MH", P, "tau_MH"),
        column(Hoist, "m_L", P, "m_L"),
        column(Hoist, "m_L_meas", P, "m_L_meas"),
        column(Hoist, "F_R", P, "F_R"),
        column(Hoist, "end_stop_H", P, "end_stop_H"),
        column(Hoist, "rope_slack", P, "rope_slack"),
        column(Hoist, "l_R_ref", C, "l_R_ref"),
        column(Hoist, "saturated_H", C, "saturated_H"),
        column(Hoist, "outside_table", C, "outside_table"),
    ]
};

/// The columns of one group, in order.
pub fn group_columns(group: Group) -> impl Iterator<Item = &'static ExtraColumn> {
    EXTRA_COLUMNS.iter().filter(move |c| c.group == group)
}

/// The extra columns a run records, in order.
pub fn recorded_columns(run: Recording) -> impl Iterator<Item = &'static ExtraColumn> {
    EXTRA_COLUMNS.iter().filter(move |c| c.group.recorded(&run))
}

/// The envelope columns of one simulator present in its FMU, split by type for one
/// batched fmi2GetReal and one fmi2GetBoolean per step, with buffers reused.
pub(crate) struct ExtraReads {
    /// (trace position among the extra columns, index in `real_values`) per Real.
    real_at: Vec<(usize, usize)>,
    real_vrs: Vec<u32>,
    real_values: Vec<f64>,
    bool_at: Vec<(usize, usize)>,
    bool_vrs: Vec<u32>,
    bool_values: Vec<bool>,
    int_at: Vec<(usize, usize)>,
    int_vrs: Vec<u32>,
    int_values: Vec<i32>,
}

impl ExtraReads {
    pub(crate) fn read(&mut self, sim: &mut Sim, row: &mut [f64]) -> Result<()> {
        if !self.real_vrs.is_empty() {
            sim.instance.get_real(&self.real_vrs, &mut self.real_values)?;
        }
        if !self.bool_vrs.is_empty() {
            sim.instance.get_boolean(&self.bool_vrs, &mut self.bool_values)?;
        }
        for &(col, i) in &self.real_at {
            row[col] = self.real_values[i];
        }
        for &(col, i) in &self.bool_at {
            row[col] = f64::from(u8::from(self.bool_values[i]));
        }
        if !self.int_vrs.is_empty() {
            sim.instance.get_integer(&self.int_vrs, &mut self.int_values)?;
        }
        for &(col, i) in &self.int_at {
            row[col] = f64::from(self.int_values[i]);
        }
        Ok(())
    }
}

/// Resolves the envelope columns against both instances: the extra columns' names, the
/// reads per simulator, and the columns left out.
pub(crate) fn envelope_reads(
    plant: &Sim,
    ctrl: &Sim,
    columns: &[ExtraColumn],
) -> Result<(Vec<String>, [ExtraReads; 2], Vec<String>)> {
    let mut names = Vec::new();
    let mut missing = Vec::new();
    let mut reads = [plant, ctrl].map(|_| ExtraReads {
        real_at: Vec::new(),
        real_vrs: Vec::new(),
        real_values: Vec::new(),
        bool_at: Vec::new(),
        bool_vrs: Vec::new(),
        bool_values: Vec::new(),
        int_at: Vec::new(),
        int_vrs: Vec::new(),
        int_values: Vec::new(),
    });
    for &ExtraColumn { name: column, simulator, variable, .. } in columns {
        let (sim, r) = match simulator {
            Simulator::Plant => (plant, &mut reads[0]),
            Simulator::Controller => (ctrl, &mut reads[1]),
        };
        let col = names.len();
        match sim.has(variable) {
            Some(VarType::Real) => {
                r.real_at.push((col, r.real_vrs.len()));
                r.real_vrs.push(sim.vr(variable));
            }
            Some(VarType::Boolean) => {
                r.bool_at.push((col, r.bool_vrs.len()));
                r.bool_vrs.push(sim.vr(variable));
            }
            Some(VarType::Integer) => {
                r.int_at.push((col, r.int_vrs.len()));
                r.int_vrs.push(sim.vr(variable));
            }
            other => {
                let why = match other {
                    None => "not declared",
                    Some(_) => "neither Real, Integer nor Boolean",
                };
                missing.push(format!("{column}: the {} FMU's {variable} is {why}", simulator.name()));
                continue;
            }
        }
        names.push(column.to_string());
    }
    for r in &mut reads {
        r.real_values = vec![0.0; r.real_vrs.len()];
        r.bool_values = vec![false; r.bool_vrs.len()];
        r.int_values = vec![0; r.int_vrs.len()];
    }
    Ok((names, reads, missing))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_groups_come_in_blocks_in_their_order_and_names_are_unique() {
        let groups: Vec<Group> = EXTRA_COLUMNS.iter().map(|c| c.group).collect();
        assert!(groups.windows(2).all(|w| w[0] <= w[1]), "a column out of its group's block: {groups:?}");
        let mut names: Vec<&str> = EXTRA_COLUMNS.iter().map(|c| c.name).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "a column name twice");
        assert!(names.iter().all(|n| !crate::cosim::COLUMNS.contains(n)), "an extra column repeats a fixed one");
    }

    #[test]
    fn each_predicate_picks_its_groups() {
        let picked = |run: Recording| {
            let mut groups: Vec<Group> = recorded_columns(run).map(|c| c.group).collect();
            groups.dedup();
            groups
        };
        assert!(picked(Recording::default()).is_empty(), "a plain trajectory run records no extra column");
        let expect = Recording { expect: true, ..Recording::default() };
        assert_eq!(picked(expect), [Group::Envelope]);
        assert_eq!(picked(Recording { standstill: true, ..Recording::default() }), [], "standstill needs an [expect]");
        assert_eq!(picked(Recording { standstill: true, ..expect }), [Group::Envelope, Group::Standstill]);
        assert_eq!(picked(Recording { faults: true, ..expect }), [Group::Envelope, Group::Fault]);
        assert_eq!(picked(Recording { hoist: true, ..Recording::default() }), [Group::Hoist]);
        let all = Recording { expect: true, faults: true, standstill: true, hoist: true };
        assert_eq!(recorded_columns(all).count(), EXTRA_COLUMNS.len());
        assert_eq!(group_columns(Group::Fault).next().map(|c| c.name), Some("safe_stop"));
        assert_eq!(group_columns(Group::Envelope).count(), 10);
    }
}
