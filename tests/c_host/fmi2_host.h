/* fmi2_host.h - what the C hosts of the tests share: the FMI 2.0 types they call through,
 * a logger that prints the FMU's messages, and dlsym that exits 3 on a missing symbol.
 */
#ifndef FMI2_HOST_H
#define FMI2_HOST_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

/* the FMI 2.0 types this host needs (fmi2TypesPlatform.h, fmi2FunctionTypes.h) */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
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
typedef fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                                 const fmi2Integer *);
typedef fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference *, size_t,
                                  const fmi2Boolean *);
typedef fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Integer *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): ", instance, category, (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *sym(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "missing symbol %s: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

/* the FMI 2.0 functions the hosts call, looked up in one binary */
typedef struct {
    Instantiate instantiate;
    SetupExperiment setup;
    Simple enter, exit_init, terminate;
    SetReal set_real;
    GetReal get_real;
    SetInteger set_integer;
    GetInteger get_integer;
    SetBoolean set_boolean;
    DoStep do_step;
    FreeInstance free_instance;
} Fmi2;

/* dlopen ``binary`` and look its functions up into ``f``; exit 3 if it cannot be loaded */
static void load_fmi2(const char *binary, Fmi2 *f)
{
    void *lib = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen %s: %s\n", binary, dlerror());
        exit(3);
    }
    f->instantiate = (Instantiate)sym(lib, "fmi2Instantiate");
    f->setup = (SetupExperiment)sym(lib, "fmi2SetupExperiment");
    f->enter = (Simple)sym(lib, "fmi2EnterInitializationMode");
    f->exit_init = (Simple)sym(lib, "fmi2ExitInitializationMode");
    f->terminate = (Simple)sym(lib, "fmi2Terminate");
    f->set_real = (SetReal)sym(lib, "fmi2SetReal");
    f->get_real = (GetReal)sym(lib, "fmi2GetReal");
    f->set_integer = (SetInteger)sym(lib, "fmi2SetInteger");
    f->get_integer = (GetInteger)sym(lib, "fmi2GetInteger");
    f->set_boolean = (SetBoolean)sym(lib, "fmi2SetBoolean");
    f->do_step = (DoStep)sym(lib, "fmi2DoStep");
    f->free_instance = (FreeInstance)sym(lib, "fmi2FreeInstance");
}

#endif
