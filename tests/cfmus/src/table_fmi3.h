/* FMI 3.0 glue of the table-driven models: Model Exchange and Co-Simulation (without
 * Event Mode) in one binary, every scalar type and arrays.  Value reference 0 is the
 * independent variable `time`.  The functions every compiled FMU implements alike
 * come from components/common/fmi_c/fmi3_glue_common.h.  Included once, by
 * table_api.h. */
#ifndef TABLE_FMI3_H
#define TABLE_FMI3_H

#include "fmi3_glue_common.h"

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    return core_instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment,
                            (void (*)(void))logMessage, 1);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "Event Mode is not supported in Co-Simulation (hasEventMode=false)");
        return NULL;
    }
    inst = core_instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment,
                            (void (*)(void))logMessage, 0);
    return inst;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    INSTANCE("fmi3EnterInitializationMode");
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    inst->s.time = startTime;
    inst->last_successful_time = startTime;
    inst->phase = PHASE_INITIALIZATION;
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    INSTANCE("fmi3ExitInitializationMode");
    return (fmi3Status)core_exit_initialization(inst);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    INSTANCE("fmi3EnterEventMode");
    if (core_require(inst, PHASE_CONTINUOUS, "fmi3EnterEventMode") != MODEL_OK) return fmi3Error;
    inst->phase = PHASE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return fmi3Error;
    memset(&inst->s, 0, sizeof inst->s);
    table_reset(&inst->s.data);
    inst->dirty = 1;
    inst->phase = PHASE_INSTANTIATED;
    return fmi3OK;
}

#define GET_SET(type_name, c_type, var_type)                                                        \
    fmi3Status fmi3Get##type_name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                                  size_t nValueReferences, c_type values[], size_t nValues) {       \
        INSTANCE("fmi3Get" #type_name);                                                              \
        return (fmi3Status)core_get(inst, "fmi3Get" #type_name, valueReferences, nValueReferences,  \
                                    var_type, values, nValues);                                      \
    }                                                                                                \
    fmi3Status fmi3Set##type_name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                                  size_t nValueReferences, const c_type values[], size_t nValues) { \
        INSTANCE("fmi3Set" #type_name);                                                              \
        return (fmi3Status)core_set(inst, "fmi3Set" #type_name, valueReferences, nValueReferences,  \
                                    var_type, values, nValues);                                      \
    }
GET_SET(Float32, fmi3Float32, T_FLOAT32)
GET_SET(Float64, fmi3Float64, T_FLOAT64)
GET_SET(Int8, fmi3Int8, T_INT8)
GET_SET(UInt8, fmi3UInt8, T_UINT8)
GET_SET(Int16, fmi3Int16, T_INT16)
GET_SET(UInt16, fmi3UInt16, T_UINT16)
GET_SET(Int32, fmi3Int32, T_INT32)
GET_SET(UInt32, fmi3UInt32, T_UINT32)
GET_SET(Int64, fmi3Int64, T_INT64)
GET_SET(UInt64, fmi3UInt64, T_UINT64)
GET_SET(Boolean, fmi3Boolean, T_BOOLEAN)

/* --- Model Exchange ---------------------------------------------------------------- */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    EventResult r;
    INSTANCE("fmi3UpdateDiscreteStates");
    if (core_require(inst, PHASE_EVENT, "fmi3UpdateDiscreteStates") != MODEL_OK) return fmi3Error;
    core_event_update(inst, &r);
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = r.terminate ? fmi3True : fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = r.values_changed ? fmi3True : fmi3False;
    *nextEventTimeDefined = r.next_time_defined ? fmi3True : fmi3False;
    *nextEventTime = r.next_time;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    INSTANCE("fmi3EnterContinuousTimeMode");
    if (core_require(inst, PHASE_EVENT, "fmi3EnterContinuousTimeMode") != MODEL_OK) return fmi3Error;
    inst->phase = PHASE_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    INSTANCE("fmi3CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (core_require(inst, PHASE_CONTINUOUS, "fmi3CompletedIntegratorStep") != MODEL_OK) return fmi3Error;
    ensure_updated(inst);
    *enterEventMode = model_completed_step(inst) ? fmi3True : fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    INSTANCE("fmi3SetTime");
    inst->s.time = time;
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    INSTANCE("fmi3SetContinuousStates");
    if (nContinuousStates != N_STATES ||
        core_require(inst, PHASE_CONTINUOUS, "fmi3SetContinuousStates") != MODEL_OK)
        return fmi3Error;
    table_set_states(&inst->s.data, continuousStates);
    inst->dirty = 1;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    INSTANCE("fmi3GetContinuousStateDerivatives");
    if (nContinuousStates != N_STATES) return fmi3Error;
    ensure_updated(inst);
    table_get_derivatives(&inst->s.data, derivatives);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    INSTANCE("fmi3GetEventIndicators");
    if (nEventIndicators != N_EVENT_INDICATORS) return fmi3Error;
    ensure_updated(inst);
    table_get_indicators(&inst->s.data, eventIndicators);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    INSTANCE("fmi3GetContinuousStates");
    if (nContinuousStates != N_STATES) return fmi3Error;
    table_get_states(&inst->s.data, continuousStates);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    size_t i;
    INSTANCE("fmi3GetNominalsOfContinuousStates");
    for (i = 0; i < nContinuousStates; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    INSTANCE("fmi3GetNumberOfEventIndicators");
    *nEventIndicators = N_EVENT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    INSTANCE("fmi3GetNumberOfContinuousStates");
    *nContinuousStates = N_STATES;
    return fmi3OK;
}

/* --- Co-Simulation ------------------------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    StepResult r;
    fmi3Status status;
    INSTANCE("fmi3DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    status = (fmi3Status)core_do_step(inst, "fmi3DoStep", currentCommunicationPoint, communicationStepSize, &r);
    /* Without Event Mode the FMU handles its events itself and only reports that it did. */
    if (eventHandlingNeeded) *eventHandlingNeeded = r.event_handled ? fmi3True : fmi3False;
    if (terminateSimulation) *terminateSimulation = r.terminate ? fmi3True : fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->last_successful_time;
    return status;
}

#endif /* TABLE_FMI3_H */
