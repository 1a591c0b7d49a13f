//! The FMI 2.0 instance state machines, Co-Simulation (FMI 2.0.4, section 4.2.4) and Model
//! Exchange (section 3.2.3), as one table: for every function, the set of states it may be
//! called in. The two share instantiated, initialization mode, terminated, error and fatal;
//! the other states belong to one interface only, so the union of both tables is each one.

/// One instance state; the discriminants are bits so that a set of states is a `u16`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum MachineState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
    /// Model Exchange.
    EventMode = 1 << 9,
    /// Model Exchange.
    ContinuousTimeMode = 1 << 10,
}

impl MachineState {
    pub const ALL: [MachineState; 11] = [
        Self::Instantiated,
        Self::InitializationMode,
        Self::StepComplete,
        Self::StepInProgress,
        Self::StepFailed,
        Self::StepCanceled,
        Self::Terminated,
        Self::Error,
        Self::Fatal,
        Self::EventMode,
        Self::ContinuousTimeMode,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Instantiated => "instantiated",
            Self::InitializationMode => "initializationMode",
            Self::StepComplete => "stepComplete",
            Self::StepInProgress => "stepInProgress",
            Self::StepFailed => "stepFailed",
            Self::StepCanceled => "stepCanceled",
            Self::Terminated => "terminated",
            Self::Error => "error",
            Self::Fatal => "fatal",
            Self::EventMode => "eventMode",
            Self::ContinuousTimeMode => "continuousTimeMode",
        }
    }

    pub fn from_bits(bits: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u16 == bits)
    }
}

use MachineState as S;

const INSTANTIATED: u16 = S::Instantiated as u16;
const INIT: u16 = S::InitializationMode as u16;
const STEP_COMPLETE: u16 = S::StepComplete as u16;
const IN_PROGRESS: u16 = S::StepInProgress as u16;
const FAILED: u16 = S::StepFailed as u16;
const CANCELED: u16 = S::StepCanceled as u16;
const TERMINATED: u16 = S::Terminated as u16;
const ERROR: u16 = S::Error as u16;
const FATAL: u16 = S::Fatal as u16;
const EVENT: u16 = S::EventMode as u16;
const CONTINUOUS: u16 = S::ContinuousTimeMode as u16;

/// The states after instantiation in which the instance still holds meaningful values.
const ALIVE: u16 = INSTANTIATED | INIT | STEP_COMPLETE | FAILED | CANCELED | TERMINATED | ERROR | EVENT | CONTINUOUS;
const READABLE: u16 = INIT | STEP_COMPLETE | FAILED | CANCELED | TERMINATED | ERROR | EVENT | CONTINUOUS;

/// The interface an instance was created for (`fmuType` of fmi2Instantiate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Self::ModelExchange => "Model Exchange",
            Self::CoSimulation => "Co-Simulation",
        }
    }
}

/// Every FMI function that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
}

impl Function {
    pub const ALL: [Function; 41] = [
        Self::SetDebugLogging,
        Self::FreeInstance,
        Self::SetupExperiment,
        Self::EnterInitializationMode,
        Self::ExitInitializationMode,
        Self::Terminate,
        Self::Reset,
        Self::GetReal,
        Self::GetInteger,
        Self::GetBoolean,
        Self::GetString,
        Self::SetReal,
        Self::SetInteger,
        Self::SetBoolean,
        Self::SetString,
        Self::GetFMUstate,
        Self::SetFMUstate,
        Self::FreeFMUstate,
        Self::SerializedFMUstateSize,
        Self::SerializeFMUstate,
        Self::DeSerializeFMUstate,
        Self::GetDirectionalDerivative,
        Self::SetRealInputDerivatives,
        Self::GetRealOutputDerivatives,
        Self::DoStep,
        Self::CancelStep,
        Self::GetStatus,
        Self::GetRealStatus,
        Self::GetIntegerStatus,
        Self::GetBooleanStatus,
        Self::GetStringStatus,
        Self::SetTime,
        Self::SetContinuousStates,
        Self::GetDerivatives,
        Self::GetEventIndicators,
        Self::GetContinuousStates,
        Self::GetNominalsOfContinuousStates,
        Self::EnterEventMode,
        Self::NewDiscreteStates,
        Self::EnterContinuousTimeMode,
        Self::CompletedIntegratorStep,
    ];

    /// The interface a function belongs to; `None` for the functions both have.
    pub const fn interface(self) -> Option<Interface> {
        use Function as F;
        match self {
            F::DoStep
            | F::CancelStep
            | F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus
            | F::SetRealInputDerivatives
            | F::GetRealOutputDerivatives => Some(Interface::CoSimulation),
            F::SetTime
            | F::SetContinuousStates
            | F::GetDerivatives
            | F::GetEventIndicators
            | F::GetContinuousStates
            | F::GetNominalsOfContinuousStates
            | F::EnterEventMode
            | F::NewDiscreteStates
            | F::EnterContinuousTimeMode
            | F::CompletedIntegratorStep => Some(Interface::ModelExchange),
            _ => None,
        }
    }

    /// The states this function may be called in.
    pub const fn allowed_states(self) -> u16 {
        use Function as F;
        match self {
            F::SetDebugLogging => ALIVE | IN_PROGRESS,
            // Freeing is always allowed, even after a fatal error: the memory is ours.
            F::FreeInstance => ALIVE | IN_PROGRESS | FATAL,
            F::SetupExperiment | F::EnterInitializationMode => INSTANTIATED,
            F::ExitInitializationMode => INIT,
            F::Terminate => STEP_COMPLETE | FAILED | EVENT | CONTINUOUS,
            F::Reset => ALIVE,
            F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => READABLE,
            // Model Exchange: only continuous-time inputs change in continuous-time mode
            // (checked per variable); the others in event mode.
            F::SetReal => INSTANTIATED | INIT | STEP_COMPLETE | EVENT | CONTINUOUS,
            F::SetInteger | F::SetBoolean | F::SetString => INSTANTIATED | INIT | STEP_COMPLETE | EVENT,
            F::GetFMUstate
            | F::SetFMUstate
            | F::FreeFMUstate
            | F::SerializedFMUstateSize
            | F::SerializeFMUstate
            | F::DeSerializeFMUstate => ALIVE,
            F::GetDirectionalDerivative => READABLE,
            F::SetRealInputDerivatives => INSTANTIATED | INIT | STEP_COMPLETE,
            F::GetRealOutputDerivatives => STEP_COMPLETE | FAILED | CANCELED | TERMINATED | ERROR,
            F::DoStep => STEP_COMPLETE,
            F::CancelStep => IN_PROGRESS,
            F::GetStatus | F::GetRealStatus | F::GetIntegerStatus | F::GetBooleanStatus | F::GetStringStatus => {
                STEP_COMPLETE | IN_PROGRESS | FAILED | TERMINATED
            }
            F::SetTime => EVENT | CONTINUOUS,
            F::SetContinuousStates => CONTINUOUS,
            F::GetDerivatives => EVENT | CONTINUOUS | TERMINATED | ERROR,
            F::GetEventIndicators | F::GetContinuousStates => INIT | EVENT | CONTINUOUS | TERMINATED | ERROR,
            F::GetNominalsOfContinuousStates => INSTANTIATED | EVENT | CONTINUOUS | TERMINATED | ERROR,
            F::EnterEventMode => EVENT | CONTINUOUS,
            F::NewDiscreteStates | F::EnterContinuousTimeMode => EVENT,
            F::CompletedIntegratorStep => CONTINUOUS,
        }
    }

    pub fn allows(self, state: MachineState) -> bool {
        self.allowed_states() & state as u16 != 0
    }

    pub fn name(self) -> &'static str {
        use Function as F;
        match self {
            F::SetDebugLogging => "fmi2SetDebugLogging",
            F::FreeInstance => "fmi2FreeInstance",
            F::SetupExperiment => "fmi2SetupExperiment",
            F::EnterInitializationMode => "fmi2EnterInitializationMode",
            F::ExitInitializationMode => "fmi2ExitInitializationMode",
            F::Terminate => "fmi2Terminate",
            F::Reset => "fmi2Reset",
            F::GetReal => "fmi2GetReal",
            F::GetInteger => "fmi2GetInteger",
            F::GetBoolean => "fmi2GetBoolean",
            F::GetString => "fmi2GetString",
            F::SetReal => "fmi2SetReal",
            F::SetInteger => "fmi2SetInteger",
            F::SetBoolean => "fmi2SetBoolean",
            F::SetString => "fmi2SetString",
            F::GetFMUstate => "fmi2GetFMUstate",
            F::SetFMUstate => "fmi2SetFMUstate",
            F::FreeFMUstate => "fmi2FreeFMUstate",
            F::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            F::SerializeFMUstate => "fmi2SerializeFMUstate",
            F::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            F::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            F::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            F::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            F::DoStep => "fmi2DoStep",
            F::CancelStep => "fmi2CancelStep",
            F::GetStatus => "fmi2GetStatus",
            F::GetRealStatus => "fmi2GetRealStatus",
            F::GetIntegerStatus => "fmi2GetIntegerStatus",
            F::GetBooleanStatus => "fmi2GetBooleanStatus",
            F::GetStringStatus => "fmi2GetStringStatus",
            F::SetTime => "fmi2SetTime",
            F::SetContinuousStates => "fmi2SetContinuousStates",
            F::GetDerivatives => "fmi2GetDerivatives",
            F::GetEventIndicators => "fmi2GetEventIndicators",
            F::GetContinuousStates => "fmi2GetContinuousStates",
            F::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            F::EnterEventMode => "fmi2EnterEventMode",
            F::NewDiscreteStates => "fmi2NewDiscreteStates",
            F::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            F::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_after_initialisation() {
        for s in MachineState::ALL {
            assert_eq!(Function::DoStep.allows(s), s == MachineState::StepComplete, "{s:?}");
        }
    }

    #[test]
    fn nothing_but_free_after_fatal() {
        for f in Function::ALL {
            assert_eq!(f.allows(MachineState::Fatal), f == Function::FreeInstance, "{f:?}");
        }
    }

    #[test]
    fn error_state_allows_only_recovery_and_debugging() {
        use Function as F;
        let allowed: Vec<_> = F::ALL.into_iter().filter(|f| f.allows(MachineState::Error)).collect();
        for f in &allowed {
            assert!(
                matches!(
                    f,
                    F::SetDebugLogging
                        | F::FreeInstance
                        | F::Reset
                        | F::GetReal
                        | F::GetInteger
                        | F::GetBoolean
                        | F::GetString
                        | F::GetFMUstate
                        | F::SetFMUstate
                        | F::FreeFMUstate
                        | F::SerializedFMUstateSize
                        | F::SerializeFMUstate
                        | F::DeSerializeFMUstate
                        | F::GetDirectionalDerivative
                        | F::GetRealOutputDerivatives
                        | F::GetDerivatives
                        | F::GetEventIndicators
                        | F::GetContinuousStates
                        | F::GetNominalsOfContinuousStates
                ),
                "{f:?} must not be allowed in the error state"
            );
        }
        assert!(allowed.contains(&F::Reset) && allowed.contains(&F::SetFMUstate));
    }

    /// FMI 2.0, section 3.2.3: the Model Exchange functions in the Model Exchange states.
    #[test]
    fn model_exchange_functions_follow_the_standard_table() {
        use Function as F;
        use MachineState as S;
        let me_states =
            [S::Instantiated, S::InitializationMode, S::EventMode, S::ContinuousTimeMode, S::Terminated, S::Error];
        let table: [(F, [bool; 6]); 10] = [
            (F::SetTime, [false, false, true, true, false, false]),
            (F::SetContinuousStates, [false, false, false, true, false, false]),
            (F::GetDerivatives, [false, false, true, true, true, true]),
            (F::GetEventIndicators, [false, true, true, true, true, true]),
            (F::GetContinuousStates, [false, true, true, true, true, true]),
            (F::GetNominalsOfContinuousStates, [true, false, true, true, true, true]),
            (F::EnterEventMode, [false, false, true, true, false, false]),
            (F::NewDiscreteStates, [false, false, true, false, false, false]),
            (F::EnterContinuousTimeMode, [false, false, true, false, false, false]),
            (F::CompletedIntegratorStep, [false, false, false, true, false, false]),
        ];
        for (f, allowed) in table {
            assert_eq!(f.interface(), Some(Interface::ModelExchange), "{f:?}");
            for (s, a) in me_states.into_iter().zip(allowed) {
                assert_eq!(f.allows(s), a, "{} in {}", f.name(), s.name());
            }
            for s in [S::StepComplete, S::StepInProgress, S::StepFailed, S::StepCanceled, S::Fatal] {
                assert!(!f.allows(s), "{} in {}", f.name(), s.name());
            }
        }
        // The Co-Simulation functions never run in a Model Exchange state.
        for f in F::ALL.into_iter().filter(|f| f.interface() == Some(Interface::CoSimulation)) {
            assert!(!f.allows(S::EventMode) && !f.allows(S::ContinuousTimeMode), "{f:?}");
        }
        // The shared ones (FMI 2.0 table of section 3.2.3).
        assert!(F::Terminate.allows(S::EventMode) && F::Terminate.allows(S::ContinuousTimeMode));
        assert!(F::SetReal.allows(S::ContinuousTimeMode) && !F::SetInteger.allows(S::ContinuousTimeMode));
        assert!(F::SetBoolean.allows(S::EventMode) && F::GetReal.allows(S::ContinuousTimeMode));
        assert!(!F::SetupExperiment.allows(S::EventMode) && !F::ExitInitializationMode.allows(S::EventMode));
    }

    #[test]
    fn state_bits_round_trip() {
        for s in MachineState::ALL {
            assert_eq!(MachineState::from_bits(s as u16), Some(s));
        }
        assert_eq!(MachineState::from_bits(3), None);
    }
}
