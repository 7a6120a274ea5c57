//! The exported functions of capabilities this FMU does not have: directional derivatives, input
//! and output derivatives, asynchronous steps, and all of Model Exchange. Each returns fmi2Error
//! with a log line naming the capability flag (or element) of `modelDescription.xml` that says so.
//! They are exported because the standard requires every function to be present.
//!
//! Safety of every export: as in [`super::exports`]; none of them reads its array arguments.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::call_state::Call;
use super::guard::{guard, Failure};
use super::types::*;

/// Why directional derivatives are refused.
pub const NO_DIRECTIONAL_DERIVATIVE: &str = "providesDirectionalDerivative is false";
/// Why input derivatives are refused.
pub const NO_INPUT_DERIVATIVES: &str =
    "canInterpolateInputs is false: inputs are held constant over a communication step";
/// Why output derivatives are refused.
pub const NO_OUTPUT_DERIVATIVES: &str = "maxOutputDerivativeOrder is 0";
/// Why canceling is refused.
pub const NO_ASYNC: &str =
    "canRunAsynchronuously is false: fmi2DoStep never returns fmi2Pending, there is no step to cancel";
/// Why Model Exchange calls are refused.
pub const NO_MODEL_EXCHANGE: &str =
    "this FMU implements co-simulation only: modelDescription.xml has no <ModelExchange> element";

/// fmi2Error with `reason`, after the usual checks of the guard.
unsafe fn refuse(c: fmi2Component, call: Call, reason: &str) -> fmi2Status {
    // SAFETY: FMI contract (module doc).
    unsafe { guard(c, call, |_| Err(Failure::refused(reason))) }
}

/// One refusing export: name, parameters, the [`Call`] and the reason.
macro_rules! refused_exports {
    ($($export:ident($($arg:ident: $t:ty),*) => $call:ident, $reason:expr;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $export(c: fmi2Component $(, $arg: $t)*) -> fmi2Status {
            // SAFETY: FMI contract (module doc).
            unsafe { refuse(c, Call::$call, $reason) }
        }
    )*};
}

refused_exports! {
    fmi2GetDirectionalDerivative(
        _vUnknown_ref: *const fmi2ValueReference, _nUnknown: usize,
        _vKnown_ref: *const fmi2ValueReference, _nKnown: usize,
        _dvKnown: *const fmi2Real, _dvUnknown: *mut fmi2Real
    ) => GetDirectionalDerivative, NO_DIRECTIONAL_DERIVATIVE;
    fmi2SetRealInputDerivatives(
        _vr: *const fmi2ValueReference, _nvr: usize, _order: *const fmi2Integer,
        _value: *const fmi2Real
    ) => SetRealInputDerivatives, NO_INPUT_DERIVATIVES;
    fmi2GetRealOutputDerivatives(
        _vr: *const fmi2ValueReference, _nvr: usize, _order: *const fmi2Integer,
        _value: *mut fmi2Real
    ) => GetRealOutputDerivatives, NO_OUTPUT_DERIVATIVES;
    fmi2CancelStep() => CancelStep, NO_ASYNC;
    fmi2EnterEventMode() => EnterEventMode, NO_MODEL_EXCHANGE;
    fmi2NewDiscreteStates(_fmi2eventInfo: *mut fmi2EventInfo) => NewDiscreteStates, NO_MODEL_EXCHANGE;
    fmi2EnterContinuousTimeMode() => EnterContinuousTimeMode, NO_MODEL_EXCHANGE;
    fmi2CompletedIntegratorStep(
        _noSetFMUStatePriorToCurrentPoint: fmi2Boolean, _enterEventMode: *mut fmi2Boolean,
        _terminateSimulation: *mut fmi2Boolean
    ) => CompletedIntegratorStep, NO_MODEL_EXCHANGE;
    fmi2SetTime(_time: fmi2Real) => SetTime, NO_MODEL_EXCHANGE;
    fmi2SetContinuousStates(_x: *const fmi2Real, _nx: usize) => SetContinuousStates, NO_MODEL_EXCHANGE;
    fmi2GetDerivatives(_derivatives: *mut fmi2Real, _nx: usize) => GetDerivatives, NO_MODEL_EXCHANGE;
    fmi2GetEventIndicators(_eventIndicators: *mut fmi2Real, _ni: usize) => GetEventIndicators, NO_MODEL_EXCHANGE;
    fmi2GetContinuousStates(_x: *mut fmi2Real, _nx: usize) => GetContinuousStates, NO_MODEL_EXCHANGE;
    fmi2GetNominalsOfContinuousStates(_x_nominal: *mut fmi2Real, _nx: usize)
        => GetNominalsOfContinuousStates, NO_MODEL_EXCHANGE;
}
