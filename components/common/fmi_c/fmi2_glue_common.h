/* FMI 2.0 functions that every compiled FMU of the project implements alike: version
 * and platform queries, debug logging, termination, freeing the instance, String
 * access (no model has String variables), the FMU state functions (memcpy of the
 * Snapshot), the unsupported derivative functions and the status functions.
 * Included once per FMU, after the glue has defined what fmi_glue_core.h asks for;
 * the glue also defines the hook glue_last_successful_time declared below.
 * Functions that take an fmi2Component name it `c` (INSTANCE relies on it). */
#ifndef FMI2_GLUE_COMMON_H
#define FMI2_GLUE_COMMON_H

#include "fmi2Functions.h"
#include "fmi_glue_core.h"

static void glue_vlog(Instance *inst, int status, const char *format, va_list args) {
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    char message[512];
    if (!logger || (status == GLUE_OK && !inst->logging_on)) return;
    vsnprintf(message, sizeof message, format, args);
    /* Already formatted: the message carries no conversion specifiers. */
    logger(inst->environment, inst->name, (fmi2Status)status, category_of_status[status], message);
}

/* Hook: the time fmi2GetRealStatus(fmi2LastSuccessfulTime) reports, s. */
static double glue_last_successful_time(const Instance *inst);

/* Declares `inst` from `c`; returns fmi2Error for no instance or a failed one. */
#define INSTANCE(function)          \
    Instance *inst = (Instance *)c; \
    if (unusable(inst, function)) return fmi2Error

static fmi2Status unsupported(fmi2Component c, const char *function) {
    if (c) glue_log((Instance *)c, fmi2Error, "%s is not supported", function);
    return fmi2Error;
}

/* Accessors of a variable type the model does not have: only empty requests succeed. */
#define FMI2_NO_GET(name, T)                                                                     \
    fmi2Status name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, T value[]) {     \
        (void)vr; (void)value;                                                                   \
        return nvr ? unsupported(c, #name) : fmi2OK;                                             \
    }
#define FMI2_NO_SET(name, T)                                                                     \
    fmi2Status name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const T value[]) { \
        (void)vr; (void)value;                                                                   \
        return nvr ? unsupported(c, #name) : fmi2OK;                                             \
    }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    if (!c) return fmi2Error;
    ((Instance *)c)->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    INSTANCE("fmi2Terminate");
    inst->phase = PHASE_TERMINATED;
    return fmi2OK;
}

void fmi2FreeInstance(fmi2Component c) { glue_free_instance((Instance *)c); }

FMI2_NO_GET(fmi2GetString, fmi2String)
FMI2_NO_SET(fmi2SetString, fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2GetFMUstate");
    if (!FMUstate || !glue_copy_to_state(FMUstate, &inst->s)) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    INSTANCE("fmi2SetFMUstate");
    if (!FMUstate) return fmi2Error;
    memcpy(&inst->s, FMUstate, sizeof(Snapshot));
    glue_state_restored(inst);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)c;
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)c; (void)FMUstate;
    *size = sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    if (!FMUstate || size != sizeof(Snapshot)) return unsupported(c, "fmi2SerializeFMUstate of this size");
    memcpy(serializedState, FMUstate, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    if (size != sizeof(Snapshot)) return unsupported(c, "fmi2DeSerializeFMUstate of this size");
    return glue_copy_to_state(FMUstate, serializedState) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (!c || s != fmi2LastSuccessfulTime) return unsupported(c, "fmi2GetRealStatus of this kind");
    *value = glue_last_successful_time((const Instance *)c);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (!c || s != fmi2Terminated) return unsupported(c, "fmi2GetBooleanStatus of this kind");
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}

#endif /* FMI2_GLUE_COMMON_H */
