/* FMI 2.0's logger is printf-like (variadic), which stable Rust cannot define: this
 * formats the message and hands it to the Rust function the environment names. */
#include <stdarg.h>
#include <stdio.h>

typedef void (*cosim_log_fn)(void *target, int status, const char *category, const char *message);

/* What the FMU's componentEnvironment points to. */
typedef struct {
    cosim_log_fn log;
    void *target;
} cosim_log_target;

void cosim_fmi2_logger(void *environment, const char *instance_name, int status,
                       const char *category, const char *message, ...) {
    (void)instance_name;
    cosim_log_target *t = (cosim_log_target *)environment;
    if (t == NULL || t->log == NULL) {
        return;
    }
    char buffer[2048];
    buffer[0] = '\0';
    if (message != NULL) {
        va_list args;
        va_start(args, message);
        vsnprintf(buffer, sizeof buffer, message, args);
        va_end(args);
    }
    t->log(t->target, status, category, buffer);
}
