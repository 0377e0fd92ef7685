/* options.h — the command line's option table, shared by the symray CLI
 * (src/cli/main.c) and the report commands (bench/): one row per option; the
 * lookup of "--name", "--name=value" and short names; parsing a value into a
 * field of the caller's struct (switches, text, repeatable text, integers and
 * numbers within a range the error names); the "options:" help listing; and
 * the one way an error reaches stderr, with the exit codes.
 *
 * Owns the mechanics only: what an option means (its row, its field, a
 * callback for a value that is more than a number) stays with the command.
 * cli_options_parse never prints or exits: errors are values (sr_error
 * naming the option and its rule); only cli_options_read and cli_report,
 * the commands' edge, print. Links only libsymray (for sr_error).
 */
#ifndef SR_CLI_OPTIONS_H
#define SR_CLI_OPTIONS_H

#include <stddef.h>
#include <stdio.h>

#include "symray.h"

/* Exit codes of every command: 0 done, 1 a runtime failure (I/O, memory),
 * 2 a bad scene or bad usage. */
enum { CLI_EXIT_RUNTIME = 1, CLI_EXIT_USAGE = 2 };

/* What a row does with its value; the field is at .offset in the caller's struct. */
typedef enum {
    CLI_OPT_SWITCH, /* int: set to 1; takes no value */
    CLI_OPT_TEXT,   /* const char *: the value (it points into argv) */
    CLI_OPT_LIST,   /* const char *[.cap], count in the int at .count_offset; repeatable, capped */
    CLI_OPT_INT,    /* int within .range */
    CLI_OPT_NUMBER, /* double, finite, within .range */
    CLI_OPT_CALL    /* .apply(target, row, value, err) */
} cli_option_kind;

/* A range of values, and how an error states it: "[0, 4096]", "(-80, 80) degrees". */
typedef struct {
    double min, max;
    int min_open, max_open; /* the end itself is excluded */
    const char *unit;       /* or NULL */
} cli_range;

/* A row's .range: [lo, hi], and (lo, hi) with a unit (or NULL). */
/* clang-format off */
#define CLI_CLOSED(lo, hi) {.min = (lo), .max = (hi)}
#define CLI_OPEN(lo, hi, unit_) {.min = (lo), .max = (hi), .min_open = 1, .max_open = 1, .unit = (unit_)}
/* clang-format on */

typedef struct cli_option cli_option;
typedef sr_status (*cli_option_apply)(void *target, const cli_option *opt, const char *value, sr_error *err);

struct cli_option {
    const char *name;       /* "--out" */
    const char *short_name; /* "-o", or NULL */
    const char *metavar;    /* the value's name in help and errors; NULL for a switch */
    unsigned commands;      /* the caller's command bits it serves; 0: every command of its table */
    cli_option_kind kind;
    size_t offset;          /* offsetof(the caller's struct, its field) */
    cli_range range;        /* CLI_OPT_INT, CLI_OPT_NUMBER */
    size_t count_offset;    /* CLI_OPT_LIST: offsetof the int count */
    size_t cap;             /* CLI_OPT_LIST: how many may be given */
    cli_option_apply apply; /* CLI_OPT_CALL */
    const char *data;       /* CLI_OPT_CALL: for apply (e.g. the scene field an alias sets) */
    const char *help;
};

/* The --help row every command has: a switch into the int field of type. */
/* clang-format off */
#define CLI_OPTION_HELP(type, field, commands_)                                                          \
    {.name = "--help", .short_name = "-h", .commands = (commands_), .kind = CLI_OPT_SWITCH,               \
     .offset = offsetof(type, field), .help = "show this help"}
/* clang-format on */

/* .rows and .n_rows of a cli_parser, from a table (an array, not a pointer). */
#define CLI_ROWS(table) .rows = (table), .n_rows = sizeof(table) / sizeof((table)[0])

/* One command's view of a table. */
typedef struct {
    const char *command; /* "render", "bench paper": named in errors ("see symray COMMAND --help") */
    const cli_option *rows;
    size_t n_rows;
    unsigned bit; /* the rows that apply: .commands has this bit, or is 0 */
    /* a word that is not an option (and every word after "--"); NULL: the command takes none */
    sr_status (*operand)(void *target, const char *arg, sr_error *err);
    const char *usage; /* for cli_options_help: "usage: ..." and what the command does */
} cli_parser;

/* Parses argv[0 .. argc) (the words after the command's name) into target,
 * whose fields start as the caller's defaults. A row's value is the next
 * word or follows "=". SR_EINVAL naming the option and its rule for an
 * option the command does not take, a missing value, a value to a switch, a
 * value out of range or too many repeats; SR_EINVAL for an operand the
 * command does not take; else whatever the operand or a row's apply returns. */
sr_status cli_options_parse(const cli_parser *p, int argc, char **argv, void *target, sr_error *err);

/* "\noptions:\n" and one line per row that applies: "  -o, --out PATH   help". */
void cli_options_print(FILE *out, const cli_parser *p);

/* p->usage, then cli_options_print. */
void cli_options_help(FILE *out, const cli_parser *p);

/* The argument handling of a command whose arguments are all options (the
 * reports): parses argv into target. On an error, reports it (cli_report,
 * "symray: ...") and returns its exit code; if the switch *help (the --help
 * row's field in target) was given, prints cli_options_help on stdout and
 * returns 0; else returns CLI_CONTINUE. */
enum { CLI_CONTINUE = -1 };
int cli_options_read(const cli_parser *p, int argc, char **argv, void *target, const int *help);

/* "PROGRAM: <field>: <message>" on stderr (the field once, if the message
 * starts with it); returns the exit code for st. */
int cli_report(const char *program, sr_status st, const sr_error *err);

#endif
