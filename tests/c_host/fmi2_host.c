/* fmi2_host.c - a minimal FMI 2.0 co-simulation importer, to run our FMUs outside Python.
 *
 * usage: fmi2_host SCRIPT
 *
 * SCRIPT is a text file:
 *   binary <path to binaries/linux64/<id>.so>
 *   guid <guid>
 *   resources <file:// URI of the resources folder>
 *   instance <name>
 *   real <vr> <value>          (zero or more: parameters, set before initialisation)
 *   integer <vr> <value>
 *   boolean <vr> <0|1>
 *   inputs <n> <vr_1> ... <vr_n>       (Real inputs, set before each step)
 *   outputs <m> <vr_1> ... <vr_m>      (Real outputs, read after each step)
 *   int_outputs <k> <vr_1> ... <vr_k>  (Integer outputs, read after each step)
 *   steps <N> <t0> <h>
 *   then N lines of n input values.
 *
 * For every step it prints t_{k+1} and the m Real and k Integer outputs, one line,
 * with %.17g (exact round trip).  Any FMI status above fmi2Warning ends the run with
 * exit code 2 after printing the FMU's log; fmi2FreeInstance is always called.
 * It goes through fmi2Instantiate, fmi2SetupExperiment, fmi2Enter/ExitInitializationMode,
 * fmi2SetReal/GetReal/GetInteger/SetBoolean, fmi2DoStep, fmi2Terminate and fmi2FreeInstance.
 */
#include <string.h>

#include "fmi2_host.h"

#define MAXV 256
#define CHECK(call, what)                                             \
    do {                                                              \
        fmi2Status st_ = (call);                                      \
        if (st_ > fmi2Warning) {                                      \
            fprintf(stderr, "%s returned status %d\n", what, (int)st_); \
            rc = 2;                                                   \
            goto done;                                                \
        }                                                             \
    } while (0)

int main(int argc, char **argv)
{
    char key[64], binary[4096] = "", guid[256] = "", resources[4096] = "", name[256] = "host";
    fmi2ValueReference par_vr[MAXV], ipar_vr[MAXV], in_vr[MAXV], out_vr[MAXV], iout_vr[MAXV];
    fmi2Real par_val[MAXV], in_val[MAXV], out_val[MAXV];
    fmi2Integer ipar_val[MAXV], iout_val[MAXV];
    fmi2ValueReference bpar_vr[MAXV];
    fmi2Boolean bpar_val[MAXV];
    size_t npar = 0, nipar = 0, nbpar = 0, nin = 0, nout = 0, niout = 0, i;
    long nsteps = 0, k;
    double t0 = 0.0, h = 0.1;
    int rc = 0;
    FILE *f;
    if (argc != 2 || !(f = fopen(argv[1], "r"))) {
        fprintf(stderr, "usage: %s SCRIPT\n", argv[0]);
        return 1;
    }
    while (nsteps == 0 && fscanf(f, "%63s", key) == 1) {
        if (!strcmp(key, "binary")) fscanf(f, "%4095s", binary);
        else if (!strcmp(key, "guid")) fscanf(f, "%255s", guid);
        else if (!strcmp(key, "resources")) fscanf(f, "%4095s", resources);
        else if (!strcmp(key, "instance")) fscanf(f, "%255s", name);
        else if (!strcmp(key, "real") && npar < MAXV) {
            fscanf(f, "%u %lf", &par_vr[npar], &par_val[npar]);
            npar++;
        } else if (!strcmp(key, "integer") && nipar < MAXV) {
            fscanf(f, "%u %d", &ipar_vr[nipar], &ipar_val[nipar]);
            nipar++;
        } else if (!strcmp(key, "boolean") && nbpar < MAXV) {
            fscanf(f, "%u %d", &bpar_vr[nbpar], &bpar_val[nbpar]);
            nbpar++;
        } else if (!strcmp(key, "inputs")) {
            fscanf(f, "%zu", &nin);
            for (i = 0; i < nin && i < MAXV; i++) fscanf(f, "%u", &in_vr[i]);
        } else if (!strcmp(key, "outputs")) {
            fscanf(f, "%zu", &nout);
            for (i = 0; i < nout && i < MAXV; i++) fscanf(f, "%u", &out_vr[i]);
        } else if (!strcmp(key, "int_outputs")) {
            fscanf(f, "%zu", &niout);
            for (i = 0; i < niout && i < MAXV; i++) fscanf(f, "%u", &iout_vr[i]);
        } else if (!strcmp(key, "steps")) {
            fscanf(f, "%ld %lf %lf", &nsteps, &t0, &h);
        } else {
            fprintf(stderr, "unknown key %s\n", key);
            return 1;
        }
    }

    Fmi2 fmu;
    load_fmi2(binary, &fmu);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmu.instantiate(name, fmi2CoSimulation, guid, resources, &cb, 0, 1);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 2;
    }
    CHECK(fmu.setup(c, 0, t0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    if (npar) CHECK(fmu.set_real(c, par_vr, npar, par_val), "fmi2SetReal (parameters)");
    if (nipar) CHECK(fmu.set_integer(c, ipar_vr, nipar, ipar_val), "fmi2SetInteger (parameters)");
    if (nbpar) CHECK(fmu.set_boolean(c, bpar_vr, nbpar, bpar_val), "fmi2SetBoolean (parameters)");
    CHECK(fmu.enter(c), "fmi2EnterInitializationMode");
    CHECK(fmu.exit_init(c), "fmi2ExitInitializationMode");
    for (k = 0; k < nsteps; k++) {
        double t = t0 + k * h;  /* counted, never accumulated */
        for (i = 0; i < nin; i++) {
            if (fscanf(f, "%lf", &in_val[i]) != 1) {
                fprintf(stderr, "input row %ld is short\n", k);
                rc = 1;
                goto done;
            }
        }
        if (nin) CHECK(fmu.set_real(c, in_vr, nin, in_val), "fmi2SetReal");
        CHECK(fmu.do_step(c, t, h, 1), "fmi2DoStep");
        if (nout) CHECK(fmu.get_real(c, out_vr, nout, out_val), "fmi2GetReal");
        if (niout) CHECK(fmu.get_integer(c, iout_vr, niout, iout_val), "fmi2GetInteger");
        printf("%.17g", t0 + (k + 1) * h);
        for (i = 0; i < nout; i++) printf(" %.17g", out_val[i]);
        for (i = 0; i < niout; i++) printf(" %d", iout_val[i]);
        putchar('\n');
    }
    CHECK(fmu.terminate(c), "fmi2Terminate");
done:
    fmu.free_instance(c);
    fclose(f);
    return rc;
}
