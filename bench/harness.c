/* Native timing of generated functions: no Python, no conversions.
 *
 *   harness [--fixed NAME FILE]... LIB PREFIX REPEATS FUNCTION...
 *
 * Loads LIB (a build's lib<robot>.so, or a group's lib<robot>_<group>.so) with dlopen, and for
 * each FUNCTION (e.g. M) finds the CasADi entry point <PREFIX>_<FUNCTION> and its sparsity/work
 * queries (PREFIX: <robot> for the core library, <robot>_<group> for a group's). Inputs are 64
 * random states in [-1, 1], except an input named NAME (CasADi's <PREFIX>_<FUNCTION>_name_in)
 * of a --fixed option: it holds the whitespace-separated numbers of FILE in every state (e.g. the
 * robot's parameters pi, so that forward dynamics factors a positive definite mass matrix).
 * Each sample times PASSES passes over the states by the thread's CPU time
 * (clock_gettime(CLOCK_THREAD_CPUTIME_ID): other load on the machine does not inflate it), less
 * the cost of reading the clock, and divides by the number of calls. Prints one line per
 * function: "name median_ns min_ns" over REPEATS samples. Compiled and run by bench/run.py and
 * bench/groups.py.
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef long long int casadi_int;
typedef int (*eval_fn)(const double**, double**, casadi_int*, double*, int);
typedef casadi_int (*count_fn)(void);
typedef const casadi_int* (*sparsity_fn)(casadi_int);
typedef int (*work_fn)(casadi_int*, casadi_int*, casadi_int*, casadi_int*);
typedef const char* (*name_fn)(casadi_int);

#define STATES 64
#define PASSES 4
#define MAX_FIXED 8

/* An input held at given values: its name and the numbers read from its file. */
typedef struct {
    const char* name;
    double* values;
    casadi_int count;
} fixed_input;

/* The numbers of PATH (whitespace separated); exits with a message when it cannot be read. */
static fixed_input read_fixed(const char* name, const char* path) {
    fixed_input f = {name, NULL, 0};
    size_t capacity = 64;
    double x;
    FILE* in = fopen(path, "r");
    if (in == NULL) {
        fprintf(stderr, "harness: cannot open %s (values of input %s)\n", path, name);
        exit(2);
    }
    f.values = malloc(sizeof(double) * capacity);
    while (fscanf(in, "%lf", &x) == 1) {
        if ((size_t)f.count == capacity) f.values = realloc(f.values, sizeof(double) * (capacity *= 2));
        f.values[f.count++] = x;
    }
    if (!feof(in)) {
        fprintf(stderr, "harness: %s: not a number after %lld values\n", path, f.count);
        exit(2);
    }
    fclose(in);
    return f;
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int compare(const void* a, const void* b) {
    double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

/* Median cost of one pair of clock readings [ns]. */
static double clock_overhead(void) {
    double samples[101];
    int i;
    for (i = 0; i < 101; ++i) {
        double t0 = now_ns();
        samples[i] = now_ns() - t0;
    }
    qsort(samples, 101, sizeof(double), compare);
    return samples[50];
}

static void* symbol(void* lib, const char* prefix, const char* name, const char* suffix) {
    char buf[256];
    void* p;
    snprintf(buf, sizeof(buf), "%s_%s%s", prefix, name, suffix);
    p = dlsym(lib, buf);
    if (p == NULL) {
        fprintf(stderr, "harness: symbol %s not found in the library\n", buf);
        exit(2);
    }
    return p;
}

/* CasADi's compressed sparsity: {nrow, ncol, 1} when dense, else {nrow, ncol, colind..., row...}
 * with colind[0] == 0 and colind[ncol] the number of nonzeros. */
static casadi_int nnz(const casadi_int* sp) { return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]]; }

int main(int argc, char** argv) {
    void* lib;
    int repeats, a, p, first = 1, n_fixed = 0;
    double overhead;
    volatile double sink = 0.0;
    fixed_input fixed[MAX_FIXED];
    while (first + 2 < argc && strcmp(argv[first], "--fixed") == 0 && n_fixed < MAX_FIXED) {
        fixed[n_fixed++] = read_fixed(argv[first + 1], argv[first + 2]);
        first += 3;
    }
    argc -= first - 1;
    argv += first - 1;
    if (argc < 5 || strcmp(argv[1], "--fixed") == 0) {
        fprintf(stderr, "usage: harness [--fixed NAME FILE]... LIB PREFIX REPEATS FUNCTION... "
                        "(at most %d --fixed)\n", MAX_FIXED);
        return 2;
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "harness: %s\n", dlerror());
        return 2;
    }
    repeats = atoi(argv[3]);
    if (repeats < 1) {
        fprintf(stderr, "harness: REPEATS must be a positive integer, got %s\n", argv[3]);
        return 2;
    }
    srand(12345);
    overhead = clock_overhead();
    for (a = 4; a < argc; ++a) {
        const char* name = argv[a];
        eval_fn f = (eval_fn)symbol(lib, argv[2], name, "");
        casadi_int n_in = ((count_fn)symbol(lib, argv[2], name, "_n_in"))();
        casadi_int n_out = ((count_fn)symbol(lib, argv[2], name, "_n_out"))();
        sparsity_fn sp_in = (sparsity_fn)symbol(lib, argv[2], name, "_sparsity_in");
        sparsity_fn sp_out = (sparsity_fn)symbol(lib, argv[2], name, "_sparsity_out");
        casadi_int sz_arg, sz_res, sz_iw, sz_w, i, k, s;
        const double** arg;
        double** res;
        double** inputs;
        casadi_int in_nnz[16];
        casadi_int* iw;
        double* w;
        double* samples = malloc(sizeof(double) * (size_t)repeats);
        ((work_fn)symbol(lib, argv[2], name, "_work"))(&sz_arg, &sz_res, &sz_iw, &sz_w);
        arg = calloc((size_t)(sz_arg + 1), sizeof(double*));
        res = calloc((size_t)(sz_res + 1), sizeof(double*));
        inputs = calloc((size_t)(n_in + 1), sizeof(double*));
        iw = calloc((size_t)(sz_iw + 1), sizeof(casadi_int));
        w = calloc((size_t)(sz_w + 1), sizeof(double));
        if (n_in > 16) {
            fprintf(stderr, "harness: %s has more than 16 inputs\n", name);
            return 2;
        }
        for (i = 0; i < n_in; ++i) {
            casadi_int m = in_nnz[i] = nnz(sp_in(i));
            const fixed_input* held = NULL;
            int j;
            if (n_fixed > 0) {
                const char* in_name = ((name_fn)symbol(lib, argv[2], name, "_name_in"))(i);
                for (j = 0; j < n_fixed; ++j)
                    if (strcmp(in_name, fixed[j].name) == 0) held = &fixed[j];
            }
            if (held != NULL && held->count != m) {
                fprintf(stderr, "harness: input %s of %s has %lld values, its file %lld\n",
                        held->name, name, m, held->count);
                return 2;
            }
            inputs[i] = malloc(sizeof(double) * (size_t)(m * STATES));
            for (k = 0; k < m * STATES; ++k)
                inputs[i][k] = held != NULL ? held->values[k % m] : 2.0 * rand() / RAND_MAX - 1.0;
        }
        for (i = 0; i < n_out; ++i) res[i] = calloc((size_t)nnz(sp_out(i)), sizeof(double));
        for (s = -repeats / 10 - 1; s < repeats; ++s) { /* the first passes warm up */
            double t0 = now_ns(), t1;
            for (p = 0; p < PASSES; ++p) {
                for (k = 0; k < STATES; ++k) {
                    for (i = 0; i < n_in; ++i) arg[i] = inputs[i] + k * in_nnz[i];
                    f(arg, res, iw, w, 0);
                    sink += res[0][0];
                }
            }
            t1 = now_ns();
            if (s >= 0) samples[s] = (t1 - t0 - overhead) / (STATES * PASSES);
        }
        qsort(samples, (size_t)repeats, sizeof(double), compare);
        printf("%s %.1f %.1f\n", name, samples[repeats / 2], samples[0]);
        fflush(stdout);
    }
    return sink == 12345.678 ? 1 : 0;
}
