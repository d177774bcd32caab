/* FMI 2.0 glue of the table-driven models: Model Exchange and Co-Simulation in one
 * binary (as the model description offers them); the functions every compiled FMU
 * implements alike come from components/common/fmi_c/fmi2_glue_common.h.  Included
 * once, by table_api.h. */
#ifndef TABLE_FMI2_H
#define TABLE_FMI2_H

#include "fmi2_glue_common.h"

static double glue_last_successful_time(const Instance *inst) { return inst->last_successful_time; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    return core_instantiate(instanceName, fmuGUID, loggingOn, functions ? functions->componentEnvironment : NULL,
                            functions ? (void (*)(void))functions->logger : NULL,
                            fmuType == fmi2ModelExchange);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INSTANCE("fmi2SetupExperiment");
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    inst->s.time = startTime;
    inst->last_successful_time = startTime;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INSTANCE("fmi2EnterInitializationMode");
    inst->phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    INSTANCE("fmi2ExitInitializationMode");
    return (fmi2Status)core_exit_initialization(inst);
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    memset(&inst->s, 0, sizeof inst->s);
    table_reset(&inst->s.data);
    inst->dirty = 1;
    inst->phase = PHASE_INSTANTIATED;
    return fmi2OK;
}

#define GET_SET(type_name, c_type, var_type)                                                      \
    fmi2Status fmi2Get##type_name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,      \
                                  c_type value[]) {                                                \
        INSTANCE("fmi2Get" #type_name);                                                            \
        return (fmi2Status)core_get(inst, "fmi2Get" #type_name, vr, nvr, var_type, value, nvr);   \
    }                                                                                              \
    fmi2Status fmi2Set##type_name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,      \
                                  const c_type value[]) {                                          \
        INSTANCE("fmi2Set" #type_name);                                                            \
        return (fmi2Status)core_set(inst, "fmi2Set" #type_name, vr, nvr, var_type, value, nvr);   \
    }
GET_SET(Real, fmi2Real, T_FLOAT64)
GET_SET(Integer, fmi2Integer, T_INT32)
GET_SET(Boolean, fmi2Boolean, T_BOOLEAN)

/* --- Model Exchange ---------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    INSTANCE("fmi2EnterEventMode");
    if (core_require(inst, PHASE_CONTINUOUS, "fmi2EnterEventMode") != MODEL_OK) return fmi2Error;
    inst->phase = PHASE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    EventResult r;
    INSTANCE("fmi2NewDiscreteStates");
    if (core_require(inst, PHASE_EVENT, "fmi2NewDiscreteStates") != MODEL_OK) return fmi2Error;
    core_event_update(inst, &r);
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = r.terminate ? fmi2True : fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = r.values_changed ? fmi2True : fmi2False;
    eventInfo->nextEventTimeDefined = r.next_time_defined ? fmi2True : fmi2False;
    eventInfo->nextEventTime = r.next_time;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    INSTANCE("fmi2EnterContinuousTimeMode");
    if (core_require(inst, PHASE_EVENT, "fmi2EnterContinuousTimeMode") != MODEL_OK) return fmi2Error;
    inst->phase = PHASE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    INSTANCE("fmi2CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (core_require(inst, PHASE_CONTINUOUS, "fmi2CompletedIntegratorStep") != MODEL_OK) return fmi2Error;
    ensure_updated(inst);
    *enterEventMode = model_completed_step(inst) ? fmi2True : fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    INSTANCE("fmi2SetTime");
    inst->s.time = time;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    INSTANCE("fmi2SetContinuousStates");
    if (nx != N_STATES || core_require(inst, PHASE_CONTINUOUS, "fmi2SetContinuousStates") != MODEL_OK)
        return fmi2Error;
    table_set_states(&inst->s.data, x);
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    INSTANCE("fmi2GetDerivatives");
    if (nx != N_STATES) return fmi2Error;
    ensure_updated(inst);
    table_get_derivatives(&inst->s.data, derivatives);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    INSTANCE("fmi2GetEventIndicators");
    if (ni != N_EVENT_INDICATORS) return fmi2Error;
    ensure_updated(inst);
    table_get_indicators(&inst->s.data, eventIndicators);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    INSTANCE("fmi2GetContinuousStates");
    if (nx != N_STATES) return fmi2Error;
    table_get_states(&inst->s.data, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    size_t i;
    INSTANCE("fmi2GetNominalsOfContinuousStates");
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* --- Co-Simulation ------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    StepResult r;
    INSTANCE("fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)core_do_step(inst, "fmi2DoStep", currentCommunicationPoint, communicationStepSize, &r);
}

#endif /* TABLE_FMI2_H */
