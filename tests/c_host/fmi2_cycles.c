/* fmi2_cycles.c - instantiate and free one FMU many times in a C process, then exit normally.
 *
 * usage: fmi2_cycles BINARY GUID RESOURCES_URI CYCLES
 *
 * Each cycle goes fmi2Instantiate, fmi2SetupExperiment, fmi2Enter/ExitInitializationMode,
 * one fmi2DoStep of 0.1 s, fmi2Terminate, fmi2FreeInstance.  The library stays loaded (as
 * an FMI host keeps it), and main returns 0, so that the C runtime's exit handlers and the
 * library's destructors run as in any host: the exit code tells whether they did so cleanly.
 * A status above fmi2Warning ends the run with exit code 2; a missing symbol with 3.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                      fmi2Real);
typedef fmi2Status (*Simple)(fmi2Component);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)category;
    if (status > fmi2Warning) fprintf(stderr, "[%d] %s: %s\n", (int)status, instance, message);
}

static void *sym(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "missing %s: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

#define CHECK(call, what)                                               \
    do {                                                                \
        if ((call) > fmi2Warning) {                                     \
            fprintf(stderr, "cycle %ld: %s failed\n", k, what);         \
            return 2;                                                   \
        }                                                               \
    } while (0)

int main(int argc, char **argv)
{
    long cycles, k = 0;
    if (argc != 5 || (cycles = atol(argv[4])) < 1) {
        fprintf(stderr, "usage: %s BINARY GUID RESOURCES_URI CYCLES\n", argv[0]);
        return 1;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen %s: %s\n", argv[1], dlerror());
        return 3;
    }
    Instantiate instantiate = (Instantiate)sym(lib, "fmi2Instantiate");
    SetupExperiment setup = (SetupExperiment)sym(lib, "fmi2SetupExperiment");
    Simple enter = (Simple)sym(lib, "fmi2EnterInitializationMode");
    Simple exit_init = (Simple)sym(lib, "fmi2ExitInitializationMode");
    Simple terminate = (Simple)sym(lib, "fmi2Terminate");
    DoStep do_step = (DoStep)sym(lib, "fmi2DoStep");
    FreeInstance free_instance = (FreeInstance)sym(lib, "fmi2FreeInstance");
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    for (k = 0; k < cycles; k++) {
        fmi2Component c = instantiate("cycle", fmi2CoSimulation, argv[2], argv[3], &cb, 0, 1);
        if (!c) {
            fprintf(stderr, "cycle %ld: fmi2Instantiate failed\n", k);
            return 2;
        }
        CHECK(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
        CHECK(enter(c), "fmi2EnterInitializationMode");
        CHECK(exit_init(c), "fmi2ExitInitializationMode");
        CHECK(do_step(c, 0.0, 0.1, 1), "fmi2DoStep");
        CHECK(terminate(c), "fmi2Terminate");
        free_instance(c);
    }
    printf("%ld cycles\n", cycles);
    return 0;
}
