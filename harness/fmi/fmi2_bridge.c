/* The FMU's Linux binary: the FMI 2.0 co-simulation C API over the Python
 * slave object, compiled by phaseplane.fmi.build (which passes MODEL_CLASS,
 * the slave's class name, and LIBPYTHON, the build Python's soname).
 *
 * Each FMI call takes the GIL and calls the method of the same role on the
 * instance of pythonfmu's Fmi2Slave API (setup_experiment, do_step, get_real,
 * _get_fmu_state, ...), imported from resources/ as pythonfmu's own binary
 * does (resources/slavemodule.txt names the entry module). Unlike that binary:
 *
 * - Python is started only when the host has no interpreter running, and is
 *   never finalized: an interpreter the bridge started lives until the
 *   process ends. (pythonfmu 0.7 finalizes it from an exit handler, after the
 *   C++ runtime has freed memory it still reads: invalid reads, and on some
 *   memory layouts an abort in free() as the host exits.)
 * - Every reference is owned exactly once: an exception releases nothing the
 *   instance still holds, so a failed call leaves the instance usable.
 * - What the slave logs at status warning or worse reaches the host's logger
 *   whatever loggingOn says; loggingOn (fmi2SetDebugLogging) switches the
 *   messages of status OK, the debug log, filtered by category.
 * - An exception the slave raises fails the call with fmi2Error; its text is
 *   logged unless the slave logged an error of its own during the call.
 *   do_step returning False is fmi2Discard; a call that logged a warning (or
 *   worse) without failing returns fmi2Warning.
 *
 * The FMI 2.0 types are declared here (fmi2TypesPlatform.h and
 * fmi2FunctionTypes.h of the standard) so that the build needs only Python.h.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef MODEL_CLASS
#error "compile with -DMODEL_CLASS=\"<class name of the slave>\""
#endif
#ifndef LIBPYTHON
#error "compile with -DLIBPYTHON=\"<soname of libpython>\""
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define FMI2_EXPORT __attribute__((visibility("default")))
#define fmi2True 1
#define fmi2False 0

typedef struct {
    PyObject *slave;       /* the Fmi2Slave instance */
    PyObject *log_queue;   /* its list of LogMsg (status, category, msg) */
    PyObject *kwargs;      /* what it was made with, for fmi2Reset */
    PyObject *strings;     /* the last fmi2GetString values, kept alive until the next call */
    PyObject *categories;  /* debug-log categories switched on; NULL: all */
    fmi2CallbackFunctions callbacks;
    char *name;
    int debug_logging;
    double last_successful_time;
} Instance;

/* --- logging -------------------------------------------------------------- */

static void log_format(const Instance *c, fmi2Status status, const char *category, const char *format)
{
    if (c->callbacks.logger)
        c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, category, format);
}

/* The FMI logger takes a printf format: a literal text has its % doubled. */
static void log_text(const Instance *c, fmi2Status status, const char *text)
{
    size_t n = 0;
    const char *p;
    char *format, *q;

    for (p = text; *p; p++)
        n += *p == '%' ? 2 : 1;
    format = malloc(n + 1);
    if (!format)
        return;
    for (p = text, q = format; *p; p++) {
        *q++ = *p;
        if (*p == '%')
            *q++ = '%';
    }
    *q = '\0';
    log_format(c, status, status >= fmi2Error ? "logStatusError" : "logAll", format);
    free(format);
}

static void log_printf(const Instance *c, fmi2Status status, const char *format, ...)
{
    char text[1024];
    va_list args;

    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    log_text(c, status, text);
}

static int debug_category_on(const Instance *c, PyObject *category)
{
    if (!c->debug_logging)
        return 0;
    if (!c->categories || !category || category == Py_None)
        return 1;
    return PySet_Contains(c->categories, category) == 1;
}

/* Pass the slave's queued messages to the host and empty the queue; return
 * the worst status among them (fmi2OK if none). Messages are printf formats,
 * as in pythonfmu. */
static fmi2Status flush_log(Instance *c)
{
    fmi2Status worst = fmi2OK;
    Py_ssize_t i, n;

    if (!c->log_queue || !PyList_Check(c->log_queue) || (n = PyList_GET_SIZE(c->log_queue)) == 0)
        return worst;
    for (i = 0; i < n; i++) {
        PyObject *item = PyList_GET_ITEM(c->log_queue, i);
        PyObject *status = PyObject_GetAttrString(item, "status");
        PyObject *category = PyObject_GetAttrString(item, "category");
        PyObject *msg = PyObject_GetAttrString(item, "msg");
        PyObject *text = msg ? PyObject_Str(msg) : NULL;
        long level = status ? PyLong_AsLong(status) : -1;
        const char *utf8 = text ? PyUnicode_AsUTF8(text) : NULL;

        if (level < fmi2OK || level > fmi2Fatal || !utf8) {
            PyErr_Clear();
        } else if (level >= fmi2Warning || debug_category_on(c, category)) {
            const char *name = category && PyUnicode_Check(category) ? PyUnicode_AsUTF8(category) : NULL;
            log_format(c, (fmi2Status)level, name ? name : "logAll", utf8);
            PyErr_Clear();
        }
        if (level > (long)worst && level <= fmi2Fatal)
            worst = (fmi2Status)level;
        Py_XDECREF(text);
        Py_XDECREF(msg);
        Py_XDECREF(category);
        Py_XDECREF(status);
    }
    PyList_SetSlice(c->log_queue, 0, n, NULL);
    PyErr_Clear();
    return worst;
}

/* After a failed call: the slave's log, then the exception's text unless the
 * slave explained itself with an error message of its own. */
static fmi2Status report_exception(Instance *c, const char *function)
{
    PyObject *type, *value, *traceback, *text;
    const char *utf8;

    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    if (flush_log(c) < fmi2Error) {
        text = value ? PyObject_Str(value) : NULL;
        utf8 = text ? PyUnicode_AsUTF8(text) : NULL;
        log_printf(c, fmi2Error, "%s: %s: %s", function, type ? ((PyTypeObject *)type)->tp_name : "error",
                   utf8 ? utf8 : "(no message)");
        Py_XDECREF(text);
    }
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    PyErr_Clear();
    return fmi2Error;
}

/* After a call that did not fail: fmi2Warning if the slave logged a warning
 * (or worse) during it, else fmi2OK. */
static fmi2Status logged_status(Instance *c)
{
    return flush_log(c) >= fmi2Warning ? fmi2Warning : fmi2OK;
}

/* The status of a call whose result (a new reference, NULL on an exception)
 * is not needed further. */
static fmi2Status finish(Instance *c, const char *function, PyObject *result)
{
    if (!result)
        return report_exception(c, function);
    Py_DECREF(result);
    return logged_status(c);
}

/* --- the interpreter ------------------------------------------------------ */

static pthread_mutex_t python_lock = PTHREAD_MUTEX_INITIALIZER;
static char python_failure[512];

/* A running interpreter, started here if the host has none; NULL, or why not. */
static const char *ensure_python(void)
{
    const char *failure = NULL;

    pthread_mutex_lock(&python_lock);
    if (python_failure[0]) {
        failure = python_failure;
    } else if (!Py_IsInitialized()) {
        PyConfig config;
        PyStatus status;

        /* libpython came as a needed library of this binary, with local symbol
         * scope: the extension modules Python imports (math, _json, ...) could
         * not resolve their Py* symbols without global scope. */
        if (!dlopen(LIBPYTHON, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL)) {
            snprintf(python_failure, sizeof python_failure, "cannot give %s global scope: %s", LIBPYTHON,
                     dlerror());
        } else {
            PyConfig_InitPythonConfig(&config);
            config.install_signal_handlers = 0; /* the host's signals stay the host's */
            config.parse_argv = 0;
            /* The model needs the standard library only (pythonfmu comes in
             * resources/): no site-packages and their .pth hooks in the host. */
            config.site_import = 0;
            status = Py_InitializeFromConfig(&config);
            PyConfig_Clear(&config);
            if (PyStatus_Exception(status))
                snprintf(python_failure, sizeof python_failure,
                         "cannot start Python %d.%d: %s%s%s (set PYTHONHOME to the prefix of that Python)",
                         PY_MAJOR_VERSION, PY_MINOR_VERSION, status.func ? status.func : "",
                         status.func ? ": " : "", status.err_msg ? status.err_msg : "unknown error");
            else
                PyEval_SaveThread(); /* release the GIL: every call takes it with PyGILState_Ensure */
        }
        if (python_failure[0])
            failure = python_failure;
    } else if ((Py_Version >> 16) != (PY_VERSION_HEX >> 16)) {
        snprintf(python_failure, sizeof python_failure,
                 "the host runs Python %lu.%lu; this FMU was built for Python %d.%d",
                 (unsigned long)(Py_Version >> 24), (unsigned long)((Py_Version >> 16) & 0xff),
                 PY_MAJOR_VERSION, PY_MINOR_VERSION);
        failure = python_failure;
    }
    pthread_mutex_unlock(&python_lock);
    return failure;
}

/* --- instances ------------------------------------------------------------ */

/* The folder of a resource location URI (file:///dir, file:/dir,
 * file://localhost/dir or a plain path), %XX escapes decoded. */
static char *resource_folder(const char *uri)
{
    const char *p = uri;
    char *folder, *q;
    size_t n;

    if (strncmp(p, "file://localhost/", 17) == 0)
        p += 16;
    else if (strncmp(p, "file:///", 8) == 0)
        p += 7;
    else if (strncmp(p, "file:/", 6) == 0)
        p += 5;
    folder = malloc(strlen(p) + 1);
    if (!folder)
        return NULL;
    for (q = folder; *p; p++) {
        unsigned int byte;
        if (p[0] == '%' && sscanf(p + 1, "%2x", &byte) == 1 && strlen(p) >= 3) {
            *q++ = (char)byte;
            p += 2;
        } else {
            *q++ = *p;
        }
    }
    *q = '\0';
    n = strlen(folder);
    while (n > 1 && folder[n - 1] == '/')
        folder[--n] = '\0';
    return folder;
}

/* The slave class from the entry module named in <resources>/slavemodule.txt,
 * imported with <resources> first on sys.path (and taken off it again: the
 * module keeps what it imported, and a Python host's sys.path stays its own). */
static PyObject *slave_class(const char *resources)
{
    PyObject *sys_path = PySys_GetObject("path"); /* borrowed */
    PyObject *folder = PyUnicode_DecodeFSDefault(resources);
    PyObject *module = NULL, *cls = NULL;
    char entry[256], *end;
    FILE *f;
    size_t length = strlen(resources) + sizeof "/slavemodule.txt";
    char *path = malloc(length);
    int inserted = 0;

    if (!folder || !path || !sys_path) {
        PyErr_NoMemory();
        goto done;
    }
    snprintf(path, length, "%s/slavemodule.txt", resources);
    f = fopen(path, "r");
    if (!f) {
        PyErr_Format(PyExc_FileNotFoundError, "cannot open %s", path);
        goto done;
    }
    entry[0] = '\0';
    if (!fgets(entry, sizeof entry, f))
        entry[0] = '\0';
    fclose(f);
    end = entry + strcspn(entry, "\r\n \t");
    *end = '\0';
    if (!entry[0]) {
        PyErr_Format(PyExc_ValueError, "%s names no module", path);
        goto done;
    }
    switch (PySequence_Contains(sys_path, folder)) {
    case 0:
        if (PyList_Insert(sys_path, 0, folder) < 0)
            goto done;
        inserted = 1;
        break;
    case -1:
        goto done;
    }
    module = PyImport_ImportModule(entry);
    if (inserted) {
        PyObject *type, *value, *traceback;
        Py_ssize_t i = PySequence_Index(sys_path, folder);
        PyErr_Fetch(&type, &value, &traceback);
        if (i >= 0)
            PySequence_DelItem(sys_path, i);
        PyErr_Clear();
        PyErr_Restore(type, value, traceback);
    }
    if (module)
        cls = PyObject_GetAttrString(module, MODEL_CLASS);
done:
    Py_XDECREF(module);
    Py_XDECREF(folder);
    free(path);
    return cls;
}

/* A new slave made from c->kwargs; on success it replaces the old one. */
static int make_slave(Instance *c, PyObject *cls)
{
    PyObject *args = PyTuple_New(0);
    PyObject *slave = args ? PyObject_Call(cls, args, c->kwargs) : NULL;
    PyObject *queue = slave ? PyObject_CallMethod(slave, "_get_log_queue", NULL) : NULL;

    Py_XDECREF(args);
    if (!queue) {
        Py_XDECREF(slave);
        return -1;
    }
    Py_XSETREF(c->slave, slave);
    Py_XSETREF(c->log_queue, queue);
    return 0;
}

static void free_instance(Instance *c)
{
    Py_CLEAR(c->slave);
    Py_CLEAR(c->log_queue);
    Py_CLEAR(c->kwargs);
    Py_CLEAR(c->strings);
    Py_CLEAR(c->categories);
    free(c->name);
    free(c);
}

FMI2_EXPORT const char *fmi2GetTypesPlatform(void)
{
    return "default";
}

FMI2_EXPORT const char *fmi2GetVersion(void)
{
    return "2.0";
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *c = calloc(1, sizeof *c);
    const char *failure;
    char *resources = NULL;
    PyObject *cls = NULL;
    PyGILState_STATE gil;

    (void)fmuGUID;
    if (!c)
        return NULL;
    if (functions)
        c->callbacks = *functions;
    c->name = strdup(instanceName ? instanceName : "");
    c->debug_logging = loggingOn != fmi2False;
    if (!c->name) {
        free(c);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_text(c, fmi2Error, "fmi2Instantiate: " MODEL_CLASS " is a co-simulation FMU only");
        goto fail_early;
    }
    if (!fmuResourceLocation || !(resources = resource_folder(fmuResourceLocation))) {
        log_text(c, fmi2Error, "fmi2Instantiate: no fmuResourceLocation");
        goto fail_early;
    }
    if ((failure = ensure_python())) {
        log_printf(c, fmi2Fatal, "fmi2Instantiate: %s", failure);
        goto fail_early;
    }
    gil = PyGILState_Ensure();
    cls = slave_class(resources);
    /* binary = "phaseplane": the slave can tell this binary from pythonfmu's. */
    c->kwargs = cls ? Py_BuildValue("{s:s, s:s, s:O, s:s}", "instance_name", c->name, "resources", resources,
                                    "visible", visible ? Py_True : Py_False, "binary", "phaseplane") : NULL;
    if (!c->kwargs || make_slave(c, cls) < 0) {
        report_exception(c, "fmi2Instantiate");
        Py_XDECREF(cls);
        free_instance(c);
        PyGILState_Release(gil);
        free(resources);
        return NULL;
    }
    Py_DECREF(cls);
    flush_log(c);
    PyGILState_Release(gil);
    free(resources);
    return c;

fail_early:
    free(resources);
    free(c->name);
    free(c);
    return NULL;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component component)
{
    PyGILState_STATE gil;

    if (!component)
        return;
    gil = PyGILState_Ensure();
    free_instance(component);
    PyGILState_Release(gil);
}

/* The body of every FMI call on an instance: NULL refused, the GIL held. */
#define BEGIN(function)                                   \
    Instance *c = component;                              \
    PyGILState_STATE gil;                                 \
    fmi2Status status;                                    \
    const char *const fmi_function = function;            \
    (void)fmi_function;                                   \
    if (!c)                                               \
        return fmi2Error;                                 \
    gil = PyGILState_Ensure();
#define END              \
    PyGILState_Release(gil); \
    return status;

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[])
{
    PyObject *known, *chosen = NULL;
    size_t i;
    BEGIN("fmi2SetDebugLogging")
    status = fmi2OK;
    if (nCategories > 0) {
        known = PyObject_GetAttrString(c->slave, "log_categories");
        chosen = PySet_New(NULL);
        for (i = 0; status == fmi2OK && known && chosen && i < nCategories; i++) {
            PyObject *name = PyUnicode_FromString(categories[i] ? categories[i] : "");
            if (!name || PySequence_Contains(known, name) != 1) {
                PyErr_Clear();
                log_printf(c, fmi2Error, "fmi2SetDebugLogging: unknown log category '%s' (see the "
                           "modelDescription's LogCategories)", categories[i] ? categories[i] : "");
                status = fmi2Error;
            } else if (PySet_Add(chosen, name) < 0) {
                status = report_exception(c, fmi_function);
            }
            Py_XDECREF(name);
        }
        if (!known || !chosen)
            status = report_exception(c, fmi_function);
        Py_XDECREF(known);
    }
    if (status == fmi2OK) {
        PyObject *all = PyUnicode_FromString("logAll");
        if (chosen && all && PySet_Contains(chosen, all) == 1)
            Py_CLEAR(chosen); /* every category */
        PyErr_Clear();
        Py_XDECREF(all);
        c->debug_logging = loggingOn != fmi2False;
        Py_XSETREF(c->categories, chosen);
    } else {
        Py_XDECREF(chosen);
    }
    END
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime, fmi2Boolean stopTimeDefined,
                                           fmi2Real stopTime)
{
    PyObject *stop, *tol;
    BEGIN("fmi2SetupExperiment")
    stop = stopTimeDefined ? PyFloat_FromDouble(stopTime) : Py_NewRef(Py_None);
    tol = toleranceDefined ? PyFloat_FromDouble(tolerance) : Py_NewRef(Py_None);
    c->last_successful_time = startTime;
    status = finish(c, fmi_function, stop && tol ? PyObject_CallMethod(c->slave, "setup_experiment", "(dOO)",
                                                                          startTime, stop, tol) : NULL);
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    END
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    BEGIN("fmi2EnterInitializationMode")
    status = finish(c, fmi_function, PyObject_CallMethod(c->slave, "enter_initialization_mode", NULL));
    END
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    BEGIN("fmi2ExitInitializationMode")
    status = finish(c, fmi_function, PyObject_CallMethod(c->slave, "exit_initialization_mode", NULL));
    END
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component component)
{
    BEGIN("fmi2Terminate")
    status = finish(c, fmi_function, PyObject_CallMethod(c->slave, "terminate", NULL));
    END
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component component)
{
    PyObject *cls;
    BEGIN("fmi2Reset")
    cls = PyObject_Type(c->slave);
    Py_CLEAR(c->strings);
    c->last_successful_time = 0.0;
    status = make_slave(c, cls) < 0 ? report_exception(c, fmi_function) : logged_status(c);
    Py_DECREF(cls);
    END
}

/* --- variables ------------------------------------------------------------ */

static PyObject *reference_list(const fmi2ValueReference vr[], size_t nvr)
{
    PyObject *list = PyList_New((Py_ssize_t)nvr);
    size_t i;

    for (i = 0; list && i < nvr; i++) {
        PyObject *item = PyLong_FromUnsignedLong(vr[i]);
        if (!item) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    return list;
}

/* slave.<method>(vrs): a sequence of nvr values (new reference), or NULL with
 * the failure reported. */
static PyObject *get_values(Instance *c, const char *function, const char *method, const fmi2ValueReference vr[],
                            size_t nvr)
{
    PyObject *vrs = reference_list(vr, nvr);
    PyObject *values = vrs ? PyObject_CallMethod(c->slave, method, "(O)", vrs) : NULL;
    PyObject *fast = values ? PySequence_Fast(values, "not a sequence") : NULL;

    Py_XDECREF(vrs);
    Py_XDECREF(values);
    if (fast && (size_t)PySequence_Fast_GET_SIZE(fast) != nvr) {
        Py_CLEAR(fast);
        PyErr_Format(PyExc_ValueError, "%s returned %zd values for %zu value references", method,
                     PySequence_Fast_GET_SIZE(values), nvr);
    }
    if (!fast)
        report_exception(c, function);
    return fast;
}

static fmi2Status set_values(Instance *c, const char *function, const char *method, const fmi2ValueReference vr[],
                             PyObject *values)
{
    PyObject *vrs = values ? reference_list((const fmi2ValueReference *)vr, (size_t)PyList_GET_SIZE(values)) : NULL;
    PyObject *result = vrs ? PyObject_CallMethod(c->slave, method, "(OO)", vrs, values) : NULL;

    Py_XDECREF(vrs);
    Py_XDECREF(values);
    return finish(c, function, result);
}

/* Getters and setters of one FMI type: CONVERT_IN makes a Python value of
 * value[i], CONVERT_OUT stores item into value[i] (an error is a Python
 * exception). */
#define GETTER(Type, CType, method, CONVERT_OUT)                                                          \
    FMI2_EXPORT fmi2Status fmi2Get##Type(fmi2Component component, const fmi2ValueReference vr[],          \
                                         size_t nvr, CType value[])                                       \
    {                                                                                                     \
        PyObject *values;                                                                                 \
        size_t i;                                                                                         \
        BEGIN("fmi2Get" #Type)                                                                            \
        status = fmi2OK;                                                                                  \
        if (nvr > 0) {                                                                                    \
            values = get_values(c, fmi_function, method, vr, nvr);                                        \
            if (!values) {                                                                                \
                status = fmi2Error;                                                                       \
            } else {                                                                                      \
                for (i = 0; i < nvr && !PyErr_Occurred(); i++) {                                          \
                    PyObject *item = PySequence_Fast_GET_ITEM(values, (Py_ssize_t)i);                     \
                    CONVERT_OUT;                                                                          \
                }                                                                                         \
                status = PyErr_Occurred() ? report_exception(c, fmi_function) : logged_status(c);        \
                Py_DECREF(values);                                                                        \
            }                                                                                             \
        }                                                                                                 \
        END                                                                                               \
    }

#define SETTER(Type, CType, method, CONVERT_IN)                                                           \
    FMI2_EXPORT fmi2Status fmi2Set##Type(fmi2Component component, const fmi2ValueReference vr[],          \
                                         size_t nvr, const CType value[])                                 \
    {                                                                                                     \
        PyObject *values;                                                                                 \
        size_t i;                                                                                         \
        BEGIN("fmi2Set" #Type)                                                                            \
        status = fmi2OK;                                                                                  \
        if (nvr > 0) {                                                                                    \
            values = PyList_New((Py_ssize_t)nvr);                                                         \
            for (i = 0; values && i < nvr; i++) {                                                         \
                PyObject *item = CONVERT_IN;                                                              \
                if (!item) {                                                                              \
                    Py_CLEAR(values);                                                                     \
                    break;                                                                                \
                }                                                                                         \
                PyList_SET_ITEM(values, (Py_ssize_t)i, item);                                             \
            }                                                                                             \
            status = values ? set_values(c, fmi_function, method, vr, values)                            \
                            : report_exception(c, fmi_function);                                          \
        }                                                                                                 \
        END                                                                                               \
    }

GETTER(Real, fmi2Real, "get_real", value[i] = PyFloat_AsDouble(item))
GETTER(Integer, fmi2Integer, "get_integer", value[i] = (fmi2Integer)PyLong_AsLong(item))
GETTER(Boolean, fmi2Boolean, "get_boolean", {
    int truth = PyObject_IsTrue(item);
    value[i] = truth > 0 ? fmi2True : fmi2False;
})
/* The strings stay valid until the next fmi2GetString on the instance. */
GETTER(String, fmi2String, "get_string", {
    if (i == 0)
        Py_XSETREF(c->strings, Py_NewRef(values));
    value[i] = PyUnicode_AsUTF8(item);
})

SETTER(Real, fmi2Real, "set_real", PyFloat_FromDouble(value[i]))
SETTER(Integer, fmi2Integer, "set_integer", PyLong_FromLong(value[i]))
SETTER(Boolean, fmi2Boolean, "set_boolean", PyBool_FromLong(value[i]))
SETTER(String, fmi2String, "set_string",
       value[i] ? PyUnicode_FromString(value[i])
                : (PyErr_Format(PyExc_ValueError, "a NULL string for value reference %u", vr[i]), NULL))

/* --- stepping ------------------------------------------------------------- */

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    PyObject *done;
    int taken;
    BEGIN("fmi2DoStep")
    (void)noSetFMUStatePriorToCurrentPoint;
    done = PyObject_CallMethod(c->slave, "do_step", "(dd)", currentCommunicationPoint, communicationStepSize);
    taken = done ? PyObject_IsTrue(done) : -1;
    Py_XDECREF(done);
    if (taken < 0) {
        status = report_exception(c, fmi_function);
    } else if (!taken) {
        flush_log(c);
        status = fmi2Discard;
    } else {
        status = logged_status(c);
        c->last_successful_time = currentCommunicationPoint + communicationStepSize;
    }
    END
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component component)
{
    BEGIN("fmi2CancelStep")
    log_text(c, fmi2Error, "fmi2CancelStep: the FMU steps synchronously: there is no step to cancel");
    status = fmi2Error;
    END
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value)
{
    BEGIN("fmi2GetRealStatus")
    status = fmi2Discard;
    if (s == fmi2LastSuccessfulTime && value) {
        *value = c->last_successful_time;
        status = fmi2OK;
    }
    END
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value)
{
    BEGIN("fmi2GetBooleanStatus")
    status = fmi2Discard;
    if (s == fmi2Terminated && value) {
        *value = fmi2False; /* the FMU never asks to end the simulation */
        status = fmi2OK;
    }
    END
}

/* The statuses of asynchronous steps (fmi2DoStepStatus, fmi2PendingStatus):
 * the FMU steps synchronously, so there are none to give. */
#define NO_STATUS(function, Type)                                                                 \
    FMI2_EXPORT fmi2Status function(fmi2Component component, const fmi2StatusKind s, Type *value) \
    {                                                                                             \
        (void)s;                                                                                  \
        (void)value;                                                                              \
        return component ? fmi2Discard : fmi2Error;                                               \
    }

NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetStringStatus, fmi2String)

/* Declared by canInterpolateInputs = false, maxOutputDerivativeOrder = 0 and
 * providesDirectionalDerivative = false: a host that calls them anyway is told so. */
#define UNSUPPORTED(function, ...)                                                    \
    FMI2_EXPORT fmi2Status function(fmi2Component component, __VA_ARGS__)             \
    {                                                                                 \
        BEGIN(#function)                                                              \
        log_text(c, fmi2Error, #function ": not supported by " MODEL_CLASS);          \
        status = fmi2Error;                                                           \
        END                                                                           \
    }

UNSUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
            const fmi2Real value[])
UNSUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
            fmi2Real value[])
UNSUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
            const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])

/* --- FMU state: a Python object owned through the fmi2FMUstate pointer ---- */

/* Store a new reference in *state, releasing the state it pointed to (the
 * standard lets a host pass one back to be overwritten). */
static fmi2Status store_state(Instance *c, const char *function, fmi2FMUstate *state, PyObject *object)
{
    if (!object)
        return report_exception(c, function);
    Py_XDECREF((PyObject *)*state);
    *state = object;
    return logged_status(c);
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state)
{
    BEGIN("fmi2GetFMUstate")
    status = state ? store_state(c, fmi_function, state, PyObject_CallMethod(c->slave, "_get_fmu_state", NULL))
                   : (log_text(c, fmi2Error, "fmi2GetFMUstate: no place for the state (NULL)"), fmi2Error);
    END
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state)
{
    BEGIN("fmi2SetFMUstate")
    status = state ? finish(c, fmi_function, PyObject_CallMethod(c->slave, "_set_fmu_state", "(O)", state))
                   : (log_text(c, fmi2Error, "fmi2SetFMUstate: no state (NULL)"), fmi2Error);
    END
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state)
{
    BEGIN("fmi2FreeFMUstate")
    if (state) {
        Py_XDECREF((PyObject *)*state);
        *state = NULL;
    }
    status = fmi2OK;
    END
}

static PyObject *state_bytes(Instance *c, fmi2FMUstate state)
{
    PyObject *bytes = PyObject_CallMethod(c->slave, "_fmu_state_to_bytes", "(O)", state);

    if (bytes && !PyBytes_Check(bytes)) {
        Py_CLEAR(bytes);
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes returned no bytes");
    }
    return bytes;
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size)
{
    PyObject *bytes;
    BEGIN("fmi2SerializedFMUstateSize")
    bytes = state && size ? state_bytes(c, state) : NULL;
    if (bytes)
        *size = (size_t)PyBytes_GET_SIZE(bytes);
    else if (!PyErr_Occurred())
        PyErr_SetString(PyExc_ValueError, "no state or no place for its size (NULL)");
    status = finish(c, fmi_function, bytes);
    END
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[],
                                             size_t size)
{
    PyObject *bytes;
    BEGIN("fmi2SerializeFMUstate")
    bytes = state && serialized ? state_bytes(c, state) : NULL;
    if (bytes && (size_t)PyBytes_GET_SIZE(bytes) != size) {
        PyErr_Format(PyExc_ValueError, "the state takes %zd bytes, not %zu (fmi2SerializedFMUstateSize)",
                     PyBytes_GET_SIZE(bytes), size);
        Py_CLEAR(bytes);
    } else if (bytes) {
        memcpy(serialized, PyBytes_AS_STRING(bytes), size);
    } else if (!PyErr_Occurred()) {
        PyErr_SetString(PyExc_ValueError, "no state or no buffer (NULL)");
    }
    status = finish(c, fmi_function, bytes);
    END
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                               fmi2FMUstate *state)
{
    PyObject *bytes;
    BEGIN("fmi2DeSerializeFMUstate")
    if (!state || (!serialized && size)) {
        log_text(c, fmi2Error, "fmi2DeSerializeFMUstate: no bytes or no place for the state (NULL)");
        status = fmi2Error;
    } else {
        bytes = PyBytes_FromStringAndSize(serialized, (Py_ssize_t)size);
        status = store_state(c, fmi_function, state,
                             bytes ? PyObject_CallMethod(c->slave, "_fmu_state_from_bytes", "(O)", bytes) : NULL);
        Py_XDECREF(bytes);
    }
    END
}
