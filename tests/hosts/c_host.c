/* A minimal FMI 2.0 co-simulation host that is not a Python process.
 *
 * usage: c_host BINARY GUID RESOURCE_URI T_STOP STEP VR_OUT [VR=VALUE ...]
 *
 * dlopens BINARY, instantiates it, sets the Real start values VR=VALUE,
 * initializes at t = 0, steps to T_STOP with a fixed STEP and prints
 * "time value" of the Real VR_OUT at the start and after every step, with
 * 17 significant digits (enough to compare doubles exactly); then
 * terminates, frees the instance, dlcloses BINARY and exits. The FMI 2.0
 * types are declared here so that the test needs no FMI headers.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Boolean;
typedef int fmi2Status; /* 0 OK, 1 warning, 2 discard, 3 error, 4 fatal, 5 pending */

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double);
typedef fmi2Status (*ComponentCall)(fmi2Component);
typedef fmi2Status (*AccessReal)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status (*DoStep)(fmi2Component, double, double, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);

static void logger(void *env, const char *instance, fmi2Status status, const char *category,
                   const char *message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", instance, status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *symbol(void *library, const char *name)
{
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "c_host: %s\n", dlerror());
        exit(3);
    }
    return f;
}

static void check(fmi2Status status, const char *call)
{
    if (status > 1) {
        fprintf(stderr, "c_host: %s returned status %d\n", call, status);
        exit(4);
    }
}

int main(int argc, char **argv)
{
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference out;
    double t_stop, step, value;
    long n, i;
    void *library;
    fmi2Component c;

    if (argc < 7) {
        fprintf(stderr, "usage: c_host BINARY GUID RESOURCE_URI T_STOP STEP VR_OUT [VR=VALUE ...]\n");
        return 2;
    }
    library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "c_host: %s\n", dlerror());
        return 3;
    }
    t_stop = atof(argv[4]);
    step = atof(argv[5]);
    out = (fmi2ValueReference)atoi(argv[6]);
    n = (long)(t_stop / step + 0.5);

    c = ((Instantiate)symbol(library, "fmi2Instantiate"))("c_host", 1 /* fmi2CoSimulation */, argv[2],
                                                           argv[3], &callbacks, 0, 1);
    if (!c) {
        fprintf(stderr, "c_host: fmi2Instantiate failed\n");
        return 4;
    }
    check(((SetupExperiment)symbol(library, "fmi2SetupExperiment"))(c, 0, 0.0, 0.0, 0, 0.0),
          "fmi2SetupExperiment");
    check(((ComponentCall)symbol(library, "fmi2EnterInitializationMode"))(c), "fmi2EnterInitializationMode");
    for (i = 7; i < argc; i++) {
        char *end;
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], &end, 10);
        value = atof(end + 1); /* skip the '=' */
        check(((AccessReal)symbol(library, "fmi2SetReal"))(c, &vr, 1, &value), "fmi2SetReal");
    }
    check(((ComponentCall)symbol(library, "fmi2ExitInitializationMode"))(c), "fmi2ExitInitializationMode");

    AccessReal get_real = (AccessReal)symbol(library, "fmi2GetReal");
    DoStep do_step = (DoStep)symbol(library, "fmi2DoStep");
    for (i = 0; i <= n; i++) {
        if (i > 0)
            check(do_step(c, (i - 1) * step, step, 1), "fmi2DoStep");
        check(get_real(c, &out, 1, &value), "fmi2GetReal");
        printf("%.17g %.17g\n", i * step, value);
    }
    check(((ComponentCall)symbol(library, "fmi2Terminate"))(c), "fmi2Terminate");
    ((FreeInstance)symbol(library, "fmi2FreeInstance"))(c);
    if (dlclose(library) != 0) {
        fprintf(stderr, "c_host: %s\n", dlerror());
        return 5;
    }
    return 0;
}
