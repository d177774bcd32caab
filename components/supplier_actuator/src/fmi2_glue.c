/* FMI 2.0 interface of the supplier actuator: Co-Simulation or Model Exchange, as the
 * build selects with SUPPLIER_MODEL_EXCHANGE (each FMU declares one interface). */
#include <math.h>

#include "instance.h"
#include "fmi2_glue_common.h" /* components/common/fmi_c */

/* doStep advances the time only when it succeeds. */
static double glue_last_successful_time(const Instance *inst) { return inst->s.time; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    const fmi2Type offered = SUPPLIER_MODEL_EXCHANGE ? fmi2ModelExchange : fmi2CoSimulation;
    (void)fmuResourceLocation; (void)visible;
    inst = glue_new_instance(instanceName, loggingOn, functions ? functions->componentEnvironment : NULL,
                             functions ? (void (*)(void))functions->logger : NULL);
    if (!inst) return NULL;
    if (fmuType != offered || !fmuGUID || strcmp(fmuGUID, MODEL_TOKEN) != 0) {
        glue_log(inst, fmi2Error, "fmi2Instantiate: %s", fmuType != offered
                 ? "this FMU offers the other interface type" : "GUID does not match the model description");
        glue_free_instance(inst);
        return NULL;
    }
    act_defaults(&inst->s.a);
    inst->model_exchange = SUPPLIER_MODEL_EXCHANGE;
    inst->dirty = 1;
    inst->phase = PHASE_INSTANTIATED;
    return inst;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INSTANCE("fmi2SetupExperiment");
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    inst->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INSTANCE("fmi2EnterInitializationMode");
    inst->phase = PHASE_INITIALIZATION;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    const char *problem;
    INSTANCE("fmi2ExitInitializationMode");
    problem = act_check(&inst->s.a);
    if (problem[0]) {
        glue_log(inst, fmi2Error, "supplier actuator: %s", problem);
        inst->phase = PHASE_FAILED;
        return fmi2Error;
    }
    act_settle(&inst->s.a);
    inst->phase = inst->model_exchange ? PHASE_EVENT : PHASE_STEPPING;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    INSTANCE("fmi2Reset");
    memset(&inst->s, 0, sizeof inst->s);
    act_defaults(&inst->s.a);
    inst->phase = PHASE_INSTANTIATED;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    size_t i;
    INSTANCE("fmi2GetReal");
    refresh(inst);
    for (i = 0; i < nvr; i++) {
        double *p = real_ref(&inst->s.a, vr[i], NULL);
        if (!p) {
            glue_log(inst, fmi2Error, "fmi2GetReal: unknown value reference %u", vr[i]);
            return fmi2Error;
        }
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    size_t i;
    INSTANCE("fmi2SetReal");
    for (i = 0; i < nvr; i++) {
        int causality;
        double *p = real_ref(&inst->s.a, vr[i], &causality);
        if (!p || !settable(inst, causality)) {
            glue_log(inst, fmi2Error, "fmi2SetReal: value reference %u cannot be set now", vr[i]);
            return fmi2Error;
        }
        *p = value[i];
    }
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    size_t i;
    INSTANCE("fmi2GetInteger");
    for (i = 0; i < nvr; i++) {
        int *p = int_ref(&inst->s.a, vr[i], NULL);
        if (!p) return unsupported(c, "fmi2GetInteger of this value reference");
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    size_t i;
    INSTANCE("fmi2SetInteger");
    for (i = 0; i < nvr; i++) {
        int causality;
        int *p = int_ref(&inst->s.a, vr[i], &causality);
        if (!p || !settable(inst, causality)) return unsupported(c, "fmi2SetInteger of this value reference now");
        *p = value[i];
    }
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    size_t i;
    INSTANCE("fmi2GetBoolean");
    refresh(inst);
    for (i = 0; i < nvr; i++) {
        int *p = bool_ref(&inst->s.a, vr[i], NULL);
        if (!p) return unsupported(c, "fmi2GetBoolean of this value reference");
        value[i] = *p ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

FMI2_NO_SET(fmi2SetBoolean, fmi2Boolean)

/* --- Model Exchange ---------------------------------------------------------------- */

static fmi2Status require(Instance *inst, int phase, const char *function) {
    if (inst->phase != phase) {
        glue_log(inst, fmi2Error, "%s: not allowed in this mode", function);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    INSTANCE("fmi2EnterEventMode");
    if (require(inst, PHASE_CONTINUOUS, "fmi2EnterEventMode") != fmi2OK) return fmi2Error;
    inst->phase = PHASE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    INSTANCE("fmi2NewDiscreteStates");
    if (require(inst, PHASE_EVENT, "fmi2NewDiscreteStates") != fmi2OK) return fmi2Error;
    /* the rate-limit switch changes the right-hand side only: no discrete state, no reinit */
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    INSTANCE("fmi2EnterContinuousTimeMode");
    if (require(inst, PHASE_EVENT, "fmi2EnterContinuousTimeMode") != fmi2OK) return fmi2Error;
    inst->phase = PHASE_CONTINUOUS;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    INSTANCE("fmi2CompletedIntegratorStep");
    (void)noSetPrior;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    INSTANCE("fmi2SetTime");
    inst->s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    INSTANCE("fmi2SetContinuousStates");
    if (nx != 2) return unsupported(c, "fmi2SetContinuousStates with nx != 2");
    inst->s.a.F_int = x[0];
    inst->s.a.dF_int = x[1];
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    INSTANCE("fmi2GetDerivatives");
    if (nx != 2) return unsupported(c, "fmi2GetDerivatives with nx != 2");
    refresh(inst);
    dx[0] = inst->s.a.der_F_int;
    dx[1] = inst->s.a.der_dF_int;
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    INSTANCE("fmi2GetEventIndicators");
    if (nz != 2) return unsupported(c, "fmi2GetEventIndicators with nz != 2");
    refresh(inst);
    z[0] = inst->s.a.z[0];
    z[1] = inst->s.a.z[1];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    INSTANCE("fmi2GetContinuousStates");
    if (nx != 2) return unsupported(c, "fmi2GetContinuousStates with nx != 2");
    x[0] = inst->s.a.F_int;
    x[1] = inst->s.a.dF_int;
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t nx) {
    INSTANCE("fmi2GetNominalsOfContinuousStates");
    if (nx != 2) return unsupported(c, "fmi2GetNominalsOfContinuousStates with nx != 2");
    nominal[0] = inst->s.a.F_max;                            /* kN */
    nominal[1] = inst->s.a.F_max * 6.283185307179586 * inst->s.a.f_c; /* kN/s */
    return fmi2OK;
}

/* --- Co-Simulation ------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    INSTANCE("fmi2DoStep");
    (void)noSetPrior;
    if (inst->phase != PHASE_STEPPING || !(h > 0.0)) {
        glue_log(inst, fmi2Error, "fmi2DoStep: not in step mode or step size %g <= 0", h);
        return fmi2Error;
    }
    act_step(&inst->s.a, h);
    inst->s.time = t + h;
    return fmi2OK;
}
