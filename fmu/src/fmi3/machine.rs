//! The FMI 3.0 instance state machine for the interfaces these FMUs have (Model Exchange,
//! Co-Simulation without Event Mode, Scheduled Execution), as a table over every function
//! of the API.
//!
//! The states are the shared [`MachineState`]s under their FMI 3.0 names: `StepComplete` is
//! Step Mode (Co-Simulation) or Clock Activation Mode (Scheduled Execution); Event Mode and
//! Continuous-Time Mode are those of Model Exchange only. Configuration Mode,
//! Reconfiguration Mode and Intermediate Update Mode are never entered (no structural
//! parameters, no intermediate update), so every function that needs them is refused in
//! every state.

use crate::machine::{Function, MachineState};

/// The interface an FMI 3.0 instance was made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
    ScheduledExecution,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
            Interface::ScheduledExecution => "Scheduled Execution",
        }
    }
}

/// Declares [`Fn3`] from one list: the enum, [`Fn3::ALL`] and each function's C name
/// (`fmi3` and the variant's name).
macro_rules! fmi3_functions {
    ($($f:ident),* $(,)?) => {
        /// Every FMI 3.0 function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Fn3 {
            $($f),*
        }

        impl Fn3 {
            pub const ALL: [Fn3; [$(stringify!($f)),*].len()] = [$(Fn3::$f),*];

            /// The function's C name.
            pub fn name(self) -> &'static str {
                match self {
                    $(Fn3::$f => concat!("fmi3", stringify!($f))),*
                }
            }
        }
    };
}

fmi3_functions!(
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat32,
    GetFloat64,
    GetInt8,
    GetUInt8,
    GetInt16,
    GetUInt16,
    GetInt32,
    GetUInt32,
    GetInt64,
    GetUInt64,
    GetBoolean,
    GetString,
    GetBinary,
    GetClock,
    SetFloat32,
    SetFloat64,
    SetInt8,
    SetUInt8,
    SetInt16,
    SetUInt16,
    SetInt32,
    SetUInt32,
    SetInt64,
    SetUInt64,
    SetBoolean,
    SetString,
    SetBinary,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
);

use MachineState as S;

/// `states` where the interface has the function, none elsewhere.
const fn only(wanted: bool, states: u16) -> u16 {
    if wanted {
        states
    } else {
        0
    }
}

const INSTANTIATED: u16 = S::Instantiated as u16;
const INIT: u16 = S::InitializationMode as u16;
const STEP: u16 = S::StepComplete as u16;
const EVENT: u16 = S::EventMode as u16;
const CONTINUOUS: u16 = S::ContinuousTimeMode as u16;
const TERMINATED: u16 = S::Terminated as u16;
const ERROR: u16 = S::Error as u16;
const FATAL: u16 = S::Fatal as u16;

impl Fn3 {
    /// The FMI 3.0 function that performs a shared operation of the instance layer.
    pub fn from_shared(f: Function) -> Fn3 {
        use Function as F;
        match f {
            F::SetDebugLogging => Fn3::SetDebugLogging,
            F::FreeInstance => Fn3::FreeInstance,
            F::SetupExperiment | F::EnterInitializationMode => Fn3::EnterInitializationMode,
            F::ExitInitializationMode => Fn3::ExitInitializationMode,
            F::Terminate => Fn3::Terminate,
            F::Reset => Fn3::Reset,
            F::GetReal => Fn3::GetFloat64,
            F::GetInteger => Fn3::GetInt32,
            F::GetBoolean => Fn3::GetBoolean,
            F::GetString => Fn3::GetString,
            F::SetReal => Fn3::SetFloat64,
            F::SetInteger => Fn3::SetInt32,
            F::SetBoolean => Fn3::SetBoolean,
            F::SetString => Fn3::SetString,
            F::GetFMUstate => Fn3::GetFMUState,
            F::SetFMUstate => Fn3::SetFMUState,
            F::FreeFMUstate => Fn3::FreeFMUState,
            F::SerializedFMUstateSize => Fn3::SerializedFMUStateSize,
            F::SerializeFMUstate => Fn3::SerializeFMUState,
            F::DeSerializeFMUstate => Fn3::DeserializeFMUState,
            F::GetDirectionalDerivative => Fn3::GetDirectionalDerivative,
            F::GetRealOutputDerivatives => Fn3::GetOutputDerivatives,
            F::DoStep => Fn3::DoStep,
            // Model Exchange: the FMI 3.0 counterparts by name.
            F::SetTime => Fn3::SetTime,
            F::SetContinuousStates => Fn3::SetContinuousStates,
            F::GetDerivatives => Fn3::GetContinuousStateDerivatives,
            F::GetEventIndicators => Fn3::GetEventIndicators,
            F::GetContinuousStates => Fn3::GetContinuousStates,
            F::GetNominalsOfContinuousStates => Fn3::GetNominalsOfContinuousStates,
            F::EnterEventMode => Fn3::EnterEventMode,
            F::NewDiscreteStates => Fn3::UpdateDiscreteStates,
            F::EnterContinuousTimeMode => Fn3::EnterContinuousTimeMode,
            F::CompletedIntegratorStep => Fn3::CompletedIntegratorStep,
            // FMI 2.0 only: no FMI 3.0 function performs them.
            F::SetRealInputDerivatives
            | F::CancelStep
            | F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus => Fn3::EnterEventMode,
        }
    }

    /// The states this function may be called in, for an instance of `interface`; 0 for a
    /// function that no state of these FMUs allows (it is refused with the reason).
    pub const fn allowed_states(self, interface: Interface) -> u16 {
        use Fn3::*;
        let me = matches!(interface, Interface::ModelExchange);
        let cs = matches!(interface, Interface::CoSimulation);
        // After initialisation: Step Mode or Clock Activation Mode, or for Model Exchange
        // Event Mode and Continuous-Time Mode; discrete-time variables change in the first
        // of each only.
        let running = if me { EVENT | CONTINUOUS } else { STEP };
        let discrete = if me { EVENT } else { STEP };
        let alive = INSTANTIATED | INIT | running | TERMINATED | ERROR;
        // Getters: after initialisation has begun, and in the error state for diagnosis.
        let readable = INIT | running | TERMINATED | ERROR;
        // Float64 inputs also in Continuous-Time Mode (the instance checks per variable that
        // they are continuous-time inputs), every other type only where discrete ones change.
        let settable_real = INSTANTIATED | INIT | running;
        let settable = INSTANTIATED | INIT | discrete;
        match self {
            SetDebugLogging => alive,
            FreeInstance => alive | FATAL,
            EnterInitializationMode => INSTANTIATED,
            ExitInitializationMode => INIT,
            Terminate => running,
            Reset => alive,
            GetFloat64 | GetInt32 | GetBoolean => readable,
            SetFloat64 => settable_real,
            SetInt32 | SetBoolean => settable,
            // Types this model has no variable of: a call naming no variable is correct.
            GetFloat32 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetUInt32 | GetInt64 | GetUInt64 | GetString
            | GetBinary => readable,
            SetFloat32 => settable_real,
            SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetUInt32 | SetInt64 | SetUInt64 | SetString | SetBinary => {
                settable
            }
            GetFMUState
            | SetFMUState
            | FreeFMUState
            | SerializedFMUStateSize
            | SerializeFMUState
            | DeserializeFMUState => alive,
            DoStep => only(cs, STEP),
            ActivateModelPartition => only(!cs && !me, STEP),
            // Clocks exist only under Scheduled Execution, whose importer reads and sets them
            // through fmi3ActivateModelPartition alone; intervals of a constant clock are
            // fixed by the modelDescription.
            GetClock | SetClock | GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal | GetShiftFraction
            | SetIntervalDecimal | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => 0,
            // Model Exchange (FMI 3.0, section 3.2): the event iteration in Event Mode, the
            // integrator's calls in Continuous-Time Mode; the model's vectors readable
            // wherever the variables are (Initialization Mode computes the initial state as a
            // getter does).
            EnterEventMode | CompletedIntegratorStep | SetContinuousStates => only(me, CONTINUOUS),
            UpdateDiscreteStates | EnterContinuousTimeMode => only(me, EVENT),
            SetTime => only(me, EVENT | CONTINUOUS),
            GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => only(me, readable),
            GetNumberOfEventIndicators | GetNumberOfContinuousStates => only(me, alive),
            // Where the derivatives are readable; an instance of a model that provides none
            // refuses with the reason (the instance checks providesDirectionalDerivatives).
            GetDirectionalDerivative => only(me, readable),
            EnterStepMode
            | GetNumberOfVariableDependencies
            | GetVariableDependencies
            | GetAdjointDerivative
            | EnterConfigurationMode
            | ExitConfigurationMode
            | EvaluateDiscreteStates
            | GetOutputDerivatives => 0,
        }
    }

    pub fn allows(self, interface: Interface, state: MachineState) -> bool {
        self.allowed_states(interface) & state as u16 != 0
    }

    /// Why a function no state allows is refused.
    pub fn unsupported_reason(self, interface: Interface) -> &'static str {
        use Fn3::*;
        match self {
            EnterStepMode if interface == Interface::ModelExchange => {
                "fmi3EnterStepMode is a Co-Simulation function; this instance is for Model Exchange"
            }
            EvaluateDiscreteStates if interface == Interface::ModelExchange => {
                "providesEvaluateDiscreteStates is false"
            }
            EnterEventMode | EnterStepMode | UpdateDiscreteStates | EvaluateDiscreteStates => {
                "this FMU has no events: hasEventMode and providesEvaluateDiscreteStates are false"
            }
            GetNumberOfVariableDependencies | GetVariableDependencies => "providesPerElementDependencies is false",
            GetDirectionalDerivative => "providesDirectionalDerivatives is false",
            GetAdjointDerivative => "providesAdjointDerivatives is false",
            EnterConfigurationMode | ExitConfigurationMode => "this FMU has no structural parameters",
            GetOutputDerivatives => "maxOutputDerivativeOrder is 0",
            DoStep if interface == Interface::ModelExchange => {
                "fmi3DoStep is a Co-Simulation function; this instance is for Model Exchange"
            }
            DoStep => "fmi3DoStep is a Co-Simulation function; this instance is for Scheduled Execution",
            ActivateModelPartition if interface == Interface::ModelExchange => {
                "fmi3ActivateModelPartition is a Scheduled Execution function; this instance is for Model Exchange"
            }
            ActivateModelPartition => {
                "fmi3ActivateModelPartition is a Scheduled Execution function; this instance is for Co-Simulation"
            }
            GetClock | SetClock | GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal | GetShiftFraction
            | SetIntervalDecimal | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => {
                if interface == Interface::CoSimulation {
                    "a Co-Simulation instance of this FMU has no clocks"
                } else if interface == Interface::ModelExchange {
                    "a Model Exchange instance of this FMU has no clocks"
                } else {
                    "the clock is constant: its interval is the modelDescription's, and it ticks through \
                     fmi3ActivateModelPartition"
                }
            }
            EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfEventIndicators
            | GetNumberOfContinuousStates => {
                if interface == Interface::CoSimulation {
                    "a Model Exchange function; this instance is for Co-Simulation"
                } else {
                    "a Model Exchange function; this instance is for Scheduled Execution"
                }
            }
            _ => "not available",
        }
    }
}

/// The FMI 3.0 name of a state.
pub fn state_name(interface: Interface, state: MachineState) -> &'static str {
    match state {
        S::Instantiated => "Instantiated",
        S::InitializationMode => "Initialization Mode",
        S::StepComplete if interface == Interface::CoSimulation => "Step Mode",
        S::StepComplete => "Clock Activation Mode",
        S::Terminated => "Terminated",
        S::Error => "error (after fmi3Error)",
        S::Fatal => "fatal (after fmi3Fatal)",
        S::EventMode => "Event Mode",
        S::ContinuousTimeMode => "Continuous-Time Mode",
        S::StepInProgress | S::StepFailed | S::StepCanceled => "(no FMI 3.0 state)",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shared_operation_keeps_its_fmi2_states_where_fmi3_has_them() {
        // Under the mapping, an FMI 3.0 function allows no state that its FMI 2.0 operation
        // refuses (the shared instance code checks the FMI 2.0 preconditions it relies on).
        for f in Function::ALL {
            let g = Fn3::from_shared(f);
            for s in MachineState::ALL {
                if g.allows(Interface::CoSimulation, s) && g != Fn3::EnterInitializationMode {
                    assert!(f.allows(s), "{} allows {s:?}, {} does not", g.name(), f.name());
                }
            }
        }
    }

    /// The same for Model Exchange, except where FMI 3.0 allows more than FMI 2.0 and the
    /// shared code computes the initial state first (the model's vectors in
    /// Initialization Mode).
    #[test]
    fn model_exchange_keeps_the_fmi2_states_of_its_shared_operations() {
        use MachineState as S;
        for f in Function::ALL {
            let g = Fn3::from_shared(f);
            for s in MachineState::ALL {
                // The FMI 2.0-only functions map to a stand-in (no FMI 3.0 function performs them).
                let stand_in = g == Fn3::EnterEventMode && f != Function::EnterEventMode;
                let extra = stand_in
                    || g == Fn3::EnterInitializationMode
                    || (s == S::InitializationMode
                        && matches!(g, Fn3::GetContinuousStateDerivatives | Fn3::GetNominalsOfContinuousStates));
                if g.allows(Interface::ModelExchange, s) && !extra {
                    assert!(f.allows(s), "{} allows {s:?}, {} does not", g.name(), f.name());
                }
            }
        }
    }

    /// FMI 3.0, section 3.2: the Model Exchange functions in the Model Exchange states, and
    /// none of them for the other interfaces.
    #[test]
    fn model_exchange_functions_follow_the_fmi3_table() {
        use Fn3::*;
        use MachineState as S;
        let states =
            [S::Instantiated, S::InitializationMode, S::EventMode, S::ContinuousTimeMode, S::Terminated, S::Error];
        let table: [(Fn3, [bool; 6]); 12] = [
            (EnterEventMode, [false, false, false, true, false, false]),
            (UpdateDiscreteStates, [false, false, true, false, false, false]),
            (EnterContinuousTimeMode, [false, false, true, false, false, false]),
            (CompletedIntegratorStep, [false, false, false, true, false, false]),
            (SetTime, [false, false, true, true, false, false]),
            (SetContinuousStates, [false, false, false, true, false, false]),
            (GetContinuousStateDerivatives, [false, true, true, true, true, true]),
            (GetEventIndicators, [false, true, true, true, true, true]),
            (GetContinuousStates, [false, true, true, true, true, true]),
            (GetNominalsOfContinuousStates, [false, true, true, true, true, true]),
            (GetNumberOfEventIndicators, [true, true, true, true, true, true]),
            (GetNumberOfContinuousStates, [true, true, true, true, true, true]),
        ];
        for (f, allowed) in table {
            for (s, a) in states.into_iter().zip(allowed) {
                assert_eq!(f.allows(Interface::ModelExchange, s), a, "{} in {s:?}", f.name());
            }
            assert!(!f.allows(Interface::ModelExchange, S::StepComplete), "{}", f.name());
            for i in [Interface::CoSimulation, Interface::ScheduledExecution] {
                assert_eq!(f.allowed_states(i), 0, "{} for {}", f.name(), i.name());
            }
        }
        // Directional derivatives where the derivatives are readable, for Model Exchange only.
        for (s, a) in states.into_iter().zip([false, true, true, true, true, true]) {
            assert_eq!(GetDirectionalDerivative.allows(Interface::ModelExchange, s), a, "{s:?}");
        }
        for i in [Interface::CoSimulation, Interface::ScheduledExecution] {
            assert_eq!(GetDirectionalDerivative.allowed_states(i), 0);
        }
        for f in [DoStep, ActivateModelPartition, EnterStepMode, GetOutputDerivatives, GetClock] {
            assert_eq!(f.allowed_states(Interface::ModelExchange), 0, "{}", f.name());
        }
        // Discrete-time variables change in Event Mode, continuous-time inputs also between events.
        assert!(SetFloat64.allows(Interface::ModelExchange, S::ContinuousTimeMode));
        assert!(!SetInt32.allows(Interface::ModelExchange, S::ContinuousTimeMode));
        assert!(SetBoolean.allows(Interface::ModelExchange, S::EventMode));
        assert!(Terminate.allows(Interface::ModelExchange, S::EventMode));
        assert!(Terminate.allows(Interface::ModelExchange, S::ContinuousTimeMode));
    }

    #[test]
    fn only_free_instance_after_fatal_and_the_step_function_follows_the_interface() {
        for i in [Interface::ModelExchange, Interface::CoSimulation, Interface::ScheduledExecution] {
            for f in Fn3::ALL {
                assert_eq!(f.allows(i, MachineState::Fatal), f == Fn3::FreeInstance, "{}", f.name());
            }
        }
        assert!(Fn3::DoStep.allows(Interface::CoSimulation, MachineState::StepComplete));
        assert!(!Fn3::DoStep.allows(Interface::ScheduledExecution, MachineState::StepComplete));
        assert!(Fn3::ActivateModelPartition.allows(Interface::ScheduledExecution, MachineState::StepComplete));
        assert!(!Fn3::ActivateModelPartition.allows(Interface::CoSimulation, MachineState::StepComplete));
    }

    #[test]
    fn names_are_distinct_fmi3_names() {
        let mut names: Vec<&str> = Fn3::ALL.iter().map(|f| f.name()).collect();
        assert!(names.iter().all(|n| n.starts_with("fmi3")));
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Fn3::ALL.len());
    }
}
