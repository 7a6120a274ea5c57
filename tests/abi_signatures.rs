//! The exported functions and C types of `src/fmi2` match the FMI 2.0 headers.
//!
//! `fmi-sys` (dev-dependency only, its build runs bindgen on the standard's headers) gives the
//! function-pointer type of every function; assigning each export to it fails to compile when a
//! parameter or return type differs. The two functions that take a struct are checked against
//! our struct, whose layout is compared field by field with the header's. The built library is
//! loaded to prove every symbol is exported under its C name.

mod abi_common;

use fmi_sys::fmi2 as standard;
use fouling_heat_exchanger::fmi2 as ours;
use fouling_heat_exchanger::fmi2::types as t;
use std::mem::{align_of, offset_of, size_of};

macro_rules! exports_match_the_standard {
    ($($name:ident: $ty:ident),* $(,)?) => {
        /// Each line compiles only if the export has the standard's signature.
        #[test]
        fn signatures_of_plain_functions() {
            $(let _: standard::$ty = Some(ours::$name);)*
        }

        /// The C names of all functions of fmi2FunctionTypes.h (with the two below).
        const STANDARD_NAMES: &[&str] = &[
            $(stringify!($name),)* "fmi2Instantiate", "fmi2NewDiscreteStates"
        ];

        #[test]
        fn every_function_is_exported_by_the_library() {
            let binding = abi_common::load_library();
            $(assert!(binding.$name.is_ok(), "{} missing", stringify!($name));)*
            assert!(binding.fmi2Instantiate.is_ok() && binding.fmi2NewDiscreteStates.is_ok());
            assert_eq!(STANDARD_NAMES.len(), 44, "fmi2FunctionTypes.h 2.0.4 declares 44 functions");
        }
    };
}

exports_match_the_standard! {
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2EnterEventMode: fmi2EnterEventModeTYPE,
    fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE,
    fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE,
    fmi2SetTime: fmi2SetTimeTYPE,
    fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE,
    fmi2GetDerivatives: fmi2GetDerivativesTYPE,
    fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE,
    fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE,
    fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
}

#[test]
fn signatures_of_functions_taking_structs() {
    let _: unsafe extern "C" fn(
        standard::fmi2String,
        standard::fmi2Type,
        standard::fmi2String,
        standard::fmi2String,
        *const t::fmi2CallbackFunctions,
        standard::fmi2Boolean,
        standard::fmi2Boolean,
    ) -> standard::fmi2Component = ours::fmi2Instantiate;
    let _: unsafe extern "C" fn(
        standard::fmi2Component,
        *mut t::fmi2EventInfo,
    ) -> standard::fmi2Status = ours::fmi2NewDiscreteStates;
}

/// Size, alignment and the offset of every listed field agree.
macro_rules! same_layout {
    ($ours:ty, $theirs:ty: $($field:ident),*) => {
        assert_eq!(size_of::<$ours>(), size_of::<$theirs>());
        assert_eq!(align_of::<$ours>(), align_of::<$theirs>());
        $(assert_eq!(offset_of!($ours, $field), offset_of!($theirs, $field), stringify!($field));)*
    };
}

#[test]
fn callback_struct_has_the_header_layout_and_field_types() {
    same_layout!(t::fmi2CallbackFunctions, standard::fmi2CallbackFunctions:
        logger, allocateMemory, freeMemory, stepFinished, componentEnvironment);
    let ours = t::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // Each line compiles only if the field types are the header's (the variadic logger too).
    let _: standard::fmi2CallbackLogger = ours.logger;
    let _: standard::fmi2CallbackAllocateMemory = ours.allocateMemory;
    let _: standard::fmi2CallbackFreeMemory = ours.freeMemory;
    let _: standard::fmi2StepFinished = ours.stepFinished;
    let _: standard::fmi2ComponentEnvironment = ours.componentEnvironment;
}

#[test]
fn event_info_has_the_header_layout() {
    same_layout!(t::fmi2EventInfo, standard::fmi2EventInfo:
        newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime);
}

#[test]
fn enumerators_and_platform_strings_are_the_headers() {
    let statuses = [
        t::fmi2OK,
        t::fmi2Warning,
        t::fmi2Discard,
        t::fmi2Error,
        t::fmi2Fatal,
        t::fmi2Pending,
    ];
    let theirs = [
        standard::fmi2Status_fmi2OK,
        standard::fmi2Status_fmi2Warning,
        standard::fmi2Status_fmi2Discard,
        standard::fmi2Status_fmi2Error,
        standard::fmi2Status_fmi2Fatal,
        standard::fmi2Status_fmi2Pending,
    ];
    assert_eq!(statuses, theirs);
    assert_eq!(t::fmi2ModelExchange, standard::fmi2Type_fmi2ModelExchange);
    assert_eq!(t::fmi2CoSimulation, standard::fmi2Type_fmi2CoSimulation);
    let kinds = [
        t::fmi2DoStepStatus,
        t::fmi2PendingStatus,
        t::fmi2LastSuccessfulTime,
        t::fmi2Terminated,
    ];
    let theirs = [
        standard::fmi2StatusKind_fmi2DoStepStatus,
        standard::fmi2StatusKind_fmi2PendingStatus,
        standard::fmi2StatusKind_fmi2LastSuccessfulTime,
        standard::fmi2StatusKind_fmi2Terminated,
    ];
    assert_eq!(kinds, theirs);
    assert_eq!(
        t::fmi2TypesPlatform.to_bytes_with_nul(),
        standard::fmi2TypesPlatform
    );
    assert_eq!(t::fmi2Version.to_bytes_with_nul(), standard::fmi2Version);
    assert_eq!(t::fmi2True as u32, standard::fmi2True);
    assert_eq!(t::fmi2False as u32, standard::fmi2False);
}
