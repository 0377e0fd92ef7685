/* server.h — the one entry point of the render service, for the CLI's
 * command table (`symray serve`). The rest
 * of src/server is private to it, and src/server is the only code that
 * includes microhttpd.h (this header does not, so callers need not).
 */
#ifndef SYMRAY_SERVER_H
#define SYMRAY_SERVER_H

/* Runs the daemon with argv after "serve" (argv[0] is the first option).
 * Returns the exit code: 0 after a clean SIGTERM/SIGINT shutdown, 1 if it
 * could not start, 2 for a bad option. Prints its URL on stderr once listening. */
int symray_serve_main(int argc, char **argv);

#endif
