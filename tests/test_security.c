/* test_security.c — key files (parser, permissions, keygen) and CURVE with the ZAP allow-list
 * end to end: a server process (a bound publisher on tcp://, a bound subscriber on ipc://)
 * and three client processes (an allow-listed key, an unknown key, no keys). The unknown and
 * the plain client receive nothing and inject nothing (0 messages in either direction), the
 * allowed one both; the server counts and logs the refusals. Processes, not threads: the key
 * directory is per process, and each is forked before any ZeroMQ context exists. */
#include "check.h"

#include <fcntl.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <netinet/in.h>
#include <unistd.h>

#include "quamo/security.h"
#include "quamo/transport.h"

static quamo_keyfile s_kf;

static quamo_err parse(const char *text)
{
    return quamo_keyfile_parse(text, strlen(text), "f", &s_kf);
}

static void parser(void)
{
    const char *k = "hpn1(Gsag=OwKl6E(McoLG+dZ?K{&Ijv}V&oLK[/"; /* a real key */
    char ok[512];
    snprintf(ok, sizeof ok, "# comment\n\n  alice   %s  \r\n*\t%s\nbob %s", k, k, k);
    CHECK(parse(ok) == QUAMO_OK && s_kf.n == 3, "3 entries: %s", quamo_last_error());
    CHECK(quamo_keyfile_find(&s_kf, "*") && quamo_keyfile_find(&s_kf, "bob") &&
              !quamo_keyfile_find(&s_kf, "carol"),
          "find by word");
    CHECK(parse("# only a comment\n") == QUAMO_OK && s_kf.n == 0, "comments only");
    CHECK(parse("alice\n") == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "f:1:"),
          "one field refused with the line: %s", quamo_last_error());
    snprintf(ok, sizeof ok, "\nalice %s extra\n", k);
    CHECK(parse(ok) == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "f:2:"),
          "three fields refused at line 2: %s", quamo_last_error());
    CHECK(parse("alice abc\n") == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "40"),
          "short key: %s", quamo_last_error());
    CHECK(parse("alice hpn1(Gsag=OwKl6E(McoLG+dZ?K{&Ijv}V&oLK[\"\n") == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "Z85"),
          "non-Z85 byte: %s", quamo_last_error());
    char nul[] = "alice x\0y";
    CHECK(quamo_keyfile_parse(nul, sizeof nul - 1, "f", &s_kf) == QUAMO_ERR_INVALID,
          "NUL refused");
    /* a key holding '#' is a key, not a comment */
    const char *hash = "J4KaAy<(vDT<PL+y48%q3nV-L2ZAOU49X#cimbn}";
    snprintf(ok, sizeof ok, "x %s\n", hash);
    CHECK(parse(ok) == QUAMO_OK && s_kf.n == 1 && !strcmp(s_kf.entry[0].z85, hash),
          "'#' inside a key: %s", quamo_last_error());
}

static void write_file(const char *path, const char *text, int mode)
{
    FILE *f = fopen(path, "w");
    CHECK(f != NULL, "write %s", path);
    if (!f) return;
    fputs(text, f);
    fclose(f);
    chmod(path, (mode_t)mode);
}

static void keygen_and_permissions(const char *tmp)
{
    char dir[600], path[700], pub[QUAMO_KEY_Z85_LEN + 1];
    snprintf(dir, sizeof dir, "%s/k", tmp);
    CHECK(quamo_security_keygen(dir, 0, pub) == QUAMO_OK, "keygen: %s", quamo_last_error());
    struct stat st;
    snprintf(path, sizeof path, "%s/node.key", dir);
    CHECK(stat(path, &st) == 0 && (st.st_mode & 0777) == 0600, "node.key is 0600: %o",
          (unsigned)st.st_mode);
    CHECK(stat(dir, &st) == 0 && (st.st_mode & 0777) == 0700, "dir is 0700");
    CHECK(quamo_security_keygen(dir, 0, NULL) == QUAMO_ERR_INVALID, "no silent overwrite");
    CHECK(quamo_security_use(dir) == QUAMO_OK && !strcmp(quamo_security_dir(), dir),
          "usable: %s", quamo_last_error());
    chmod(path, 0640);
    CHECK(quamo_security_use(dir) == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "0600") &&
              !strchr(quamo_last_error(), '\n'),
          "group-readable secret refused in one line: %s", quamo_last_error());
    CHECK(!strcmp(quamo_security_dir(), dir), "the previous configuration stays");
    chmod(path, 0600);
    CHECK(quamo_security_keygen(dir, 1, pub) == QUAMO_OK, "--force replaces");
    /* a public key that is not the secret's */
    char text[256];
    snprintf(text, sizeof text, "public hpn1(Gsag=OwKl6E(McoLG+dZ?K{&Ijv}V&oLK[/\n");
    FILE *f = fopen(path, "r");
    char line[128] = "", secret[128] = "";
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "secret ", 7)) snprintf(secret, sizeof secret, "%s", line);
    if (f) fclose(f);
    strncat(text, secret, sizeof text - strlen(text) - 1);
    write_file(path, text, 0600);
    CHECK(quamo_security_use(dir) == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "keypair"),
          "mismatched pair refused: %s", quamo_last_error());
    snprintf(path, sizeof path, "%s/clients", dir);
    CHECK(quamo_security_keygen(dir, 1, pub) == QUAMO_OK, "rewritten");
    write_file(path, "alice notakey\n", 0644);
    CHECK(quamo_security_use(dir) == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "clients:1"),
          "bad allow-list names file and line: %s", quamo_last_error());
    CHECK(quamo_security_use(NULL) == QUAMO_OK && !strcmp(quamo_security_dir(), ""), "off");
}

/* ---- end to end, one process per role ---- */

#define RUN_MS 2500
static int s_port;
static char s_tmp[512];
static int s_logged;

static void count_log(void *user, const char *line)
{
    (void)user;
    if (strstr(line, "refused")) s_logged++;
}

static void write_result(const char *name, const char *text)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s.result", s_tmp, name);
    FILE *f = fopen(path, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static int send_pose(quamo_pub *pub, const char *source, uint64_t seq)
{
    quamo_pose_msg m;
    quamo_pose_msg_init(&m);
    quamo_header_init(&m.header, quamo_clock_realtime_ns(), seq, source, 0);
    uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    size_t n;
    if (quamo_pose_msg_encode(&m, buf, sizeof buf, &n) != QUAMO_OK) return -1;
    return quamo_pub_send(pub, "pose/raw", buf, n) == QUAMO_OK ? 0 : -1;
}

/* the server: publishes on tcp, takes in on ipc, counts what came from whom */
static int server(const char *keys)
{
    if (quamo_security_use(keys) != QUAMO_OK) return 10;
    quamo_security_set_log(count_log, NULL);
    char out[64], in[700];
    snprintf(out, sizeof out, "@tcp://127.0.0.1:%d", s_port);
    snprintf(in, sizeof in, "@ipc://%s/in", s_tmp);
    quamo_pub *pub = quamo_pub_new(out);
    quamo_sub *sub = quamo_sub_new(in);
    if (!pub || !sub || quamo_sub_subscribe(sub, "", NULL) != QUAMO_OK) return 11;
    long from_allowed = 0, from_unknown = 0, from_plain = 0;
    int64_t end = quamo_clock_monotonic_ns() + (RUN_MS + 500) * QUAMO_NS_PER_MS;
    for (uint64_t seq = 0; quamo_clock_monotonic_ns() < end; seq++) {
        send_pose(pub, "server", seq);
        quamo_sub_msg m;
        while (quamo_sub_recv(sub, seq % 2 ? 5 : 0, &m) == QUAMO_OK) {
            from_allowed += !strcmp(m.header.source, "allowed");
            from_unknown += !strcmp(m.header.source, "unknown");
            from_plain += !strcmp(m.header.source, "plain");
        }
    }
    char text[256];
    snprintf(text, sizeof text, "%ld %ld %ld %llu %llu %d\n", from_allowed, from_unknown,
             from_plain, (unsigned long long)quamo_security_denied(),
             (unsigned long long)quamo_security_admitted(), s_logged);
    quamo_pub_destroy(&pub);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    write_result("server", text);
    return 0;
}

/* a client: subscribes over tcp, publishes over ipc as source name */
static int client(const char *keys, const char *name)
{
    if (keys && quamo_security_use(keys) != QUAMO_OK) return 10;
    char out[64], in[700];
    snprintf(out, sizeof out, ">tcp://127.0.0.1:%d", s_port);
    snprintf(in, sizeof in, ">ipc://%s/in", s_tmp);
    quamo_sub *sub = quamo_sub_new(out);
    quamo_pub *pub = quamo_pub_new(in);
    if (!pub || !sub || quamo_sub_subscribe(sub, "pose/raw", NULL) != QUAMO_OK) return 11;
    long got = 0;
    int64_t end = quamo_clock_monotonic_ns() + RUN_MS * QUAMO_NS_PER_MS;
    for (uint64_t seq = 0; quamo_clock_monotonic_ns() < end; seq++) {
        send_pose(pub, name, seq);
        quamo_sub_msg m;
        while (quamo_sub_recv(sub, 5, &m) == QUAMO_OK)
            got += !strcmp(m.header.source, "server");
    }
    char text[64];
    snprintf(text, sizeof text, "%ld\n", got);
    quamo_pub_destroy(&pub);
    quamo_sub_destroy(&sub);
    quamo_transport_shutdown();
    write_result(name, text);
    return 0;
}

static long read_result(const char *name, long *v, int max)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s.result", s_tmp, name);
    FILE *f = fopen(path, "r");
    long n = 0;
    if (f) {
        while (n < max && fscanf(f, "%ld", &v[n]) == 1)
            n++;
        fclose(f);
    }
    return n;
}

static int free_port(void)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t len = sizeof a;
    int port = -1;
    if (fd >= 0 && bind(fd, (struct sockaddr *)&a, sizeof a) == 0 &&
        getsockname(fd, (struct sockaddr *)&a, &len) == 0)
        port = ntohs(a.sin_port);
    if (fd >= 0) close(fd);
    return port;
}

static void end_to_end(void)
{
    char s[700], a[700], u[700], line[256], spub[64], apub[64];
    snprintf(s, sizeof s, "%s/server", s_tmp);
    snprintf(a, sizeof a, "%s/allowed", s_tmp);
    snprintf(u, sizeof u, "%s/unknown", s_tmp);
    CHECK(quamo_security_keygen(s, 0, spub) == QUAMO_OK && quamo_security_keygen(a, 0, apub) == 0 &&
              quamo_security_keygen(u, 0, NULL) == QUAMO_OK,
          "three keypairs");
    char path[800];
    snprintf(path, sizeof path, "%s/clients", s);
    snprintf(line, sizeof line, "allowed %s\n", apub);
    write_file(path, line, 0644);
    snprintf(line, sizeof line, "* %s\n", spub);
    snprintf(path, sizeof path, "%s/servers", a);
    write_file(path, line, 0644);
    snprintf(path, sizeof path, "%s/servers", u);
    write_file(path, line, 0644);
    s_port = free_port();
    CHECK(s_port > 0, "a free port");
    const char *names[4] = {"server", "allowed", "unknown", "plain"};
    pid_t pid[4];
    for (int i = 0; i < 4; i++) {
        pid[i] = fork();
        if (pid[i] == 0)
            _exit(i == 0 ? server(s) : client(i == 1 ? a : i == 2 ? u : NULL, names[i]));
    }
    for (int i = 0; i < 4; i++) {
        int st = 0;
        int done = check_wait_child(pid[i], 60, &st); /* a hung peer fails here, not the suite */
        CHECK(done && WIFEXITED(st) && WEXITSTATUS(st) == 0, "%s exited 0 within 60 s (status %d)",
              names[i], st);
    }
    long sv[6] = {0}, al[1] = {0}, un[1] = {-1}, pl[1] = {-1};
    CHECK(read_result("server", sv, 6) == 6, "server result");
    CHECK(read_result("allowed", al, 1) == 1 && read_result("unknown", un, 1) == 1 &&
              read_result("plain", pl, 1) == 1,
          "client results");
    printf("server got: allowed %ld, unknown %ld, plain %ld; refused %ld, admitted %ld, logged %ld\n"
           "clients got: allowed %ld, unknown %ld, plain %ld\n",
           sv[0], sv[1], sv[2], sv[3], sv[4], sv[5], al[0], un[0], pl[0]);
    CHECK(sv[0] > 50 && al[0] > 50, "the allow-listed key talks both ways");
    CHECK(sv[1] == 0 && un[0] == 0, "unknown key: 0 messages in either direction");
    CHECK(sv[2] == 0 && pl[0] == 0, "no keys: 0 messages in either direction");
    CHECK(sv[3] >= 2, "the unknown key's two connections refused and counted (%ld)", sv[3]);
    CHECK(sv[4] >= 2, "the allowed key's two connections admitted (%ld)", sv[4]);
    CHECK(sv[5] >= 1, "a refusal was logged");
}

int main(void)
{
    parser();
    if (!check_temp_dir("security", s_tmp, sizeof s_tmp)) return 1;
    keygen_and_permissions(s_tmp);
    end_to_end();
    check_remove_tree(s_tmp);
    return check_report();
}
