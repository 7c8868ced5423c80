/* test_foxglove.c — the bridge's pure parts: the Foxglove client-op parser (accepted forms,
 * every refusal with its code and message: jansson's for the JSON, ours for the fields and the
 * bounds), the messageData header, base64 and JSON string output, and the HTTP path rules
 * (quamo_bridge_http_resolve: the page, /vendor/, traversal, hidden files, symbolic links out, size
 * bound, Content-Type). */
#include "check.h"
#include "quamo/bridge.h"
#include "quamo/foxglove.h"

#include <string.h>
#include <unistd.h>

static quamo_foxglove_op s_op;

static quamo_err s_parse(const char *text)
{
    return quamo_foxglove_parse_op(text, strlen(text), &s_op);
}

static void s_expect_fail(const char *text, quamo_err code, const char *needle)
{
    quamo_err e = s_parse(text);
    CHECK(e == code, "'%s': got %d, expected %d (%s)", text, e, code, quamo_last_error());
    CHECK(strstr(quamo_last_error(), needle) != NULL, "'%s': message '%s' lacks '%s'", text,
          quamo_last_error(), needle);
}

/* text: "{\"x\":" + levels of '[' ... ']' + "}", the op object being one level more */
static char *s_nested(int levels)
{
    size_t n = 5 + 2 * (size_t)levels + 2;
    char *t = malloc(n);
    if (!t) return NULL;
    memcpy(t, "{\"x\":", 5);
    memset(t + 5, '[', (size_t)levels);
    memset(t + 5 + levels, ']', (size_t)levels);
    memcpy(t + 5 + 2 * (size_t)levels, "}", 2);
    return t;
}

static void test_parse_ok(void)
{
    CHECK(s_parse(" {\"op\":\"subscribe\",\"subscriptions\":[{\"id\":7,\"channelId\":3},"
                  "{\"channelId\":4,\"x\":[1,{\"y\":null}],\"id\":4294967295}]} ") == QUAMO_OK,
          "%s", quamo_last_error());
    CHECK(s_op.kind == QUAMO_FOXGLOVE_SUBSCRIBE && s_op.n == 2, "kind %d n %zu", s_op.kind, s_op.n);
    CHECK(s_op.subs[0].id == 7 && s_op.subs[0].channel_id == 3, "first subscription");
    CHECK(s_op.subs[1].id == 4294967295u && s_op.subs[1].channel_id == 4, "second subscription");
    /* the op after the array, escapes and numbers skipped */
    CHECK(s_parse("{\"subscriptionIds\":[1, 2 ,3],\"note\":\"a\\\"b\\u00e9\",\"n\":-1.5e-3,"
                  "\"op\":\"unsubscribe\"}") == QUAMO_OK,
          "%s", quamo_last_error());
    CHECK(s_op.kind == QUAMO_FOXGLOVE_UNSUBSCRIBE && s_op.n == 3 && s_op.subs[2].id == 3,
          "unsubscribe");
    CHECK(s_parse("{\"op\":\"subscribe\",\"subscriptions\":[]}") == QUAMO_OK && s_op.n == 0,
          "empty");
    CHECK(s_parse("{\"op\":\"getParameters\",\"parameterNames\":[\"a\"],\"id\":\"q\"}") == QUAMO_OK,
          "%s", quamo_last_error());
    CHECK(s_op.kind == QUAMO_FOXGLOVE_UNSUPPORTED && strcmp(s_op.name, "getParameters") == 0 &&
              s_op.n == 0,
          "unsupported op kept by name");
    /* not NUL-terminated: the parser stops at size */
    const char *t = "{\"op\":\"unsubscribe\",\"subscriptionIds\":[5]}GARBAGE";
    CHECK(quamo_foxglove_parse_op(t, strlen(t) - 7, &s_op) == QUAMO_OK && s_op.subs[0].id == 5,
          "size bounds the text");
    /* escapes are decoded (the old reader compared them as written) */
    CHECK(s_parse("{\"op\":\"sub\\u0073cribe\",\"subscriptions\":[]}") == QUAMO_OK &&
              s_op.kind == QUAMO_FOXGLOVE_SUBSCRIBE,
          "an escaped op name: %s kind %d", quamo_last_error(), s_op.kind);
    /* the name as one line: a control character as '?', cut between UTF-8 characters (8 + 2 *
     * 12 bytes do not fit 31: the last whole character ends at 30) */
    CHECK(s_parse("{\"op\":\"\\u001b[31mred\\u00e9\\u00e9\\u00e9\\u00e9\\u00e9\\u00e9\\u00e9\\u00e9"
                  "\\u00e9\\u00e9\\u00e9\\u00e9\"}") == QUAMO_OK,
          "%s", quamo_last_error());
    CHECK(s_op.kind == QUAMO_FOXGLOVE_UNSUPPORTED && strlen(s_op.name) == 30 &&
              strncmp(s_op.name, "?[31mred\xc3\xa9", 10) == 0 &&
              strcmp(s_op.name + 28, "\xc3\xa9") == 0,
          "name '%s' (%zu bytes)", s_op.name, strlen(s_op.name));
    /* QUAMO_FOXGLOVE_DEPTH_MAX levels, the op object counted: accepted */
    char *deep = s_nested(QUAMO_FOXGLOVE_DEPTH_MAX - 1);
    CHECK(deep && quamo_foxglove_parse_op(deep, strlen(deep), &s_op) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "\"op\" key"),
          "16 levels pass the depth check: %s", quamo_last_error());
    free(deep);
    /* QUAMO_FOXGLOVE_IDS_MAX ids, and an op of exactly QUAMO_FOXGLOVE_OP_MAX bytes */
    static char big[QUAMO_FOXGLOVE_OP_MAX];
    size_t n = (size_t)snprintf(big, sizeof big, "{\"op\":\"subscribe\",\"subscriptions\":[");
    for (int k = 0; k < QUAMO_FOXGLOVE_IDS_MAX; k++)
        n += (size_t)snprintf(big + n, sizeof big - n, "%s{\"id\":%d,\"channelId\":%d}",
                              k ? "," : "", k, 1000 + k);
    n += (size_t)snprintf(big + n, sizeof big - n, "]}");
    memset(big + n, ' ', sizeof big - n);
    CHECK(quamo_foxglove_parse_op(big, sizeof big, &s_op) == QUAMO_OK &&
              s_op.n == QUAMO_FOXGLOVE_IDS_MAX && s_op.subs[255].id == 255 &&
              s_op.subs[255].channel_id == 1255,
          "256 subscriptions in %zu bytes: %s", sizeof big, quamo_last_error());
    /* jansson reads -0 as the integer 0 (the old reader refused it) */
    CHECK(s_parse("{\"op\":\"unsubscribe\",\"subscriptionIds\":[-0]}") == QUAMO_OK && s_op.n == 1 &&
              s_op.subs[0].id == 0,
          "-0: %s", quamo_last_error());
}

static void test_parse_refused(void)
{
    /* JSON syntax: jansson's reason at the byte offset where it stopped */
    s_expect_fail("", QUAMO_ERR_PARSE, "client op: offset 0: '[' or '{' expected");
    s_expect_fail("not json", QUAMO_ERR_PARSE, "client op: offset 3:");
    s_expect_fail("[1]", QUAMO_ERR_PARSE, "a JSON object");
    s_expect_fail("{\"op\":\"subscribe\"", QUAMO_ERR_PARSE, "offset 17: '}' expected");
    s_expect_fail("{\"op\":\"subscribe\"} x", QUAMO_ERR_PARSE, "end of file expected");
    s_expect_fail("{\"op\":\"a\nb\"}", QUAMO_ERR_PARSE, "offset 8: unexpected newline");
    s_expect_fail("{\"op\":\"\\q\"}", QUAMO_ERR_PARSE, "invalid escape");
    s_expect_fail("{\"op\":\"\\u12g4\"}", QUAMO_ERR_PARSE, "invalid escape");
    s_expect_fail("{\"x\":01}", QUAMO_ERR_PARSE, "invalid token");
    s_expect_fail("{\"x\":1.}", QUAMO_ERR_PARSE, "invalid token");
    s_expect_fail("{\"x\":tru}", QUAMO_ERR_PARSE, "invalid token");
    /* strict: duplicate keys (at the top and inside a subscription), not UTF-8, \u0000, a
     * lone surrogate, an integer beyond 64 bits */
    s_expect_fail("{\"op\":\"unsubscribe\",\"op\":\"subscribe\",\"subscriptionIds\":[]}",
                  QUAMO_ERR_PARSE, "duplicate object key");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":2,\"id\":3}]}",
                  QUAMO_ERR_PARSE, "duplicate object key");
    s_expect_fail("{\"op\":\"\xff\"}", QUAMO_ERR_PARSE, "unable to decode byte 0xff");
    s_expect_fail("{\"op\":\"x\\u0000\"}", QUAMO_ERR_PARSE, "offset 15: \\u0000 is not allowed");
    s_expect_fail("{\"op\":\"\\ud800\"}", QUAMO_ERR_PARSE, "invalid Unicode");
    s_expect_fail("{\"op\":\"unsubscribe\",\"subscriptionIds\":[99999999999999999999]}",
                  QUAMO_ERR_PARSE, "too big integer");
    /* jansson quotes the client's bytes ("near '...'"): a control character goes out as '?' */
    s_expect_fail("{\"x\":\x1b[2J}", QUAMO_ERR_PARSE, "offset 6: invalid token near '?'");
    s_expect_fail("{\"op\":\"\\\x01\"}", QUAMO_ERR_PARSE, "invalid escape near '\"\\?'");
    /* jansson refuses a NULL buffer; an empty message is the same refusal either way */
    quamo_err e = quamo_foxglove_parse_op(NULL, 0, &s_op);
    CHECK(e == QUAMO_ERR_PARSE && strstr(quamo_last_error(), "offset 0: '[' or '{'"),
          "NULL, 0: %d %s", e, quamo_last_error());
    /* the fields */
    s_expect_fail("{\"x\":1}", QUAMO_ERR_INVALID, "an \"op\" key");
    s_expect_fail("{\"op\":3}", QUAMO_ERR_INVALID, "client op: \"op\": expected a string");
    s_expect_fail("{\"op\":\"subscribe\"}", QUAMO_ERR_INVALID, "\"subscriptions\"");
    s_expect_fail("{\"op\":\"unsubscribe\"}", QUAMO_ERR_INVALID, "\"subscriptionIds\"");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":{}}", QUAMO_ERR_INVALID,
                  "subscriptions: expected an array");
    s_expect_fail("{\"op\":\"unsubscribe\",\"subscriptionIds\":3}", QUAMO_ERR_INVALID,
                  "subscriptionIds: expected an array");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":1},7]}",
                  QUAMO_ERR_INVALID, "subscriptions[1]: expected an object");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1}]}", QUAMO_ERR_INVALID,
                  "subscriptions[0]: expected both \"id\" and \"channelId\"");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":-1,\"channelId\":1}]}",
                  QUAMO_ERR_INVALID, "subscriptions[0].id: expected an integer in [0, 2^32)");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":4294967296,\"channelId\":1}]}",
                  QUAMO_ERR_INVALID, "subscriptions[0].id: expected an integer in [0, 2^32)");
    /* reals are not ids, even whole ones: jansson gives 1.0 and 1e3 as reals */
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":2},"
                  "{\"id\":2,\"channelId\":1.0}]}",
                  QUAMO_ERR_INVALID, "client op: subscriptions[1].channelId: expected an integer");
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1e3,\"channelId\":2}]}",
                  QUAMO_ERR_INVALID, "subscriptions[0].id: expected an integer");
    s_expect_fail("{\"op\":\"unsubscribe\",\"subscriptionIds\":[1.5]}", QUAMO_ERR_INVALID,
                  "subscriptionIds[0]: expected an integer");
    s_expect_fail("{\"op\":\"unsubscribe\",\"subscriptionIds\":[4, 2.0]}", QUAMO_ERR_INVALID,
                  "subscriptionIds[1]: expected an integer in [0, 2^32)");
    s_expect_fail("{\"op\":\"unsubscribe\",\"subscriptionIds\":[\"1\"]}", QUAMO_ERR_INVALID,
                  "subscriptionIds[0]");
    /* nesting: one level over ours, and past jansson's own 2048 */
    char *deep = s_nested(QUAMO_FOXGLOVE_DEPTH_MAX);
    if (deep)
        s_expect_fail(deep, QUAMO_ERR_TOO_BIG, "\"x\": expected at most 16 levels of nesting");
    free(deep);
    deep = s_nested(3000);
    if (deep) {
        s_expect_fail(deep, QUAMO_ERR_TOO_BIG, "expected at most 16 levels of nesting");
        CHECK(strstr(quamo_last_error(), "client op: offset 20") != NULL, "jansson's limit: %s",
              quamo_last_error());
    }
    free(deep);
    /* too deep inside a subscription: found before the fields are read */
    s_expect_fail("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":1,\"p\":"
                  "[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]}]}",
                  QUAMO_ERR_TOO_BIG, "\"subscriptions\": expected at most 16 levels");
    /* more ids than one op may carry */
    static char many[8192];
    strcpy(many, "{\"op\":\"unsubscribe\",\"subscriptionIds\":[0");
    for (int k = 1; k <= QUAMO_FOXGLOVE_IDS_MAX; k++)
        strcat(many, ",1");
    strcat(many, "]}");
    s_expect_fail(many, QUAMO_ERR_TOO_BIG, "subscriptionIds: 257 ids, expected at most 256");
    strcpy(many, "{\"op\":\"subscribe\",\"subscriptions\":[{}");
    for (int k = 1; k <= QUAMO_FOXGLOVE_IDS_MAX; k++)
        strcat(many, ",{}");
    strcat(many, "]}");
    s_expect_fail(many, QUAMO_ERR_TOO_BIG, "subscriptions: 257 entries, expected at most 256");
    /* over QUAMO_FOXGLOVE_OP_MAX: refused before parsing (a valid op padded by one space) */
    static char huge[QUAMO_FOXGLOVE_OP_MAX + 1];
    memset(huge, ' ', sizeof huge);
    memcpy(huge, "{\"op\":\"x\"}", 10);
    e = quamo_foxglove_parse_op(huge, sizeof huge, &s_op);
    CHECK(e == QUAMO_ERR_TOO_BIG &&
              strstr(quamo_last_error(), "65537 bytes: expected at most 65536"),
          "over 64 KiB: %d %s", e, quamo_last_error());
    CHECK(quamo_foxglove_parse_op(huge, sizeof huge - 1, &s_op) == QUAMO_OK, "64 KiB: %s",
          quamo_last_error());
}

static void test_output(void)
{
    uint8_t h[QUAMO_FOXGLOVE_HEADER_BYTES];
    quamo_foxglove_message_header(h, 0x04030201u, 0x0807060504030201ull);
    const uint8_t want[] = {1, 1, 2, 3, 4, 1, 2, 3, 4, 5, 6, 7, 8};
    CHECK(memcmp(h, want, sizeof want) == 0, "messageData header little endian");
    char *buf = NULL;
    size_t len = 0;
    FILE *m = open_memstream(&buf, &len);
    quamo_foxglove_base64(m, (const uint8_t *)"Man", 3);
    fputc('|', m);
    quamo_foxglove_base64(m, (const uint8_t *)"Ma", 2);
    fputc('|', m);
    quamo_foxglove_base64(m, (const uint8_t *)"M", 1);
    fputc('|', m);
    quamo_foxglove_json_string(m, "a\"b\\c\n\x01\xff\xc3\xa9", 10);
    fclose(m);
    CHECK(strcmp(buf, "TWFu|TWE=|TQ==|\"a\\\"b\\\\c\\u000a\\u0001\\ufffd\xc3\xa9\"") == 0, "got %s",
          buf);
    free(buf);
}

static void s_write(const char *dir, const char *name, const char *text)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static void s_expect_http(const char *web, const char *vendor, const char *uri, quamo_err code,
                          const char *mime_prefix)
{
    char out[QUAMO_BRIDGE_PATH_MAX];
    const char *mime = NULL;
    size_t size = 0;
    quamo_err e = quamo_bridge_http_resolve(web, vendor, uri, 64, out, &mime, &size);
    CHECK(e == code, "%s: got %d, expected %d (%s)", uri, e, code, quamo_last_error());
    if (e == QUAMO_OK && mime_prefix)
        CHECK(strncmp(mime, mime_prefix, strlen(mime_prefix)) == 0, "%s: %s", uri, mime);
}

static void test_http(void)
{
    char rootbuf[256];
    char *root = check_temp_dir("foxglove", rootbuf, sizeof rootbuf);
    if (!root) {
        CHECK(0, "temp dir");
        return;
    }
    char web[512], vendor[512], sub[600], link[600];
    snprintf(web, sizeof web, "%s/web", root);
    snprintf(vendor, sizeof vendor, "%s/vendor", root);
    snprintf(sub, sizeof sub, "%s/sub", web);
    mkdir(web, 0755);
    mkdir(vendor, 0755);
    mkdir(sub, 0755);
    s_write(web, "index.html", "<html>");
    s_write(web, "app.js", "x");
    s_write(web, ".secret", "x");
    s_write(sub, "a.json", "{}");
    s_write(web, "big.txt",
            "0123456789012345678901234567890123456789012345678901234567890123456789");
    s_write(root, "outside.txt", "x");
    s_write(vendor, "three.module.js", "x");
    snprintf(link, sizeof link, "%s/out.txt", web);
    CHECK(symlink("../outside.txt", link) == 0, "symlink");
    snprintf(link, sizeof link, "%s/in.js", web);
    CHECK(symlink("app.js", link) == 0, "symlink");
    s_expect_http(web, vendor, "/", QUAMO_OK, "text/html");
    s_expect_http(web, vendor, "/app.js", QUAMO_OK, "text/javascript");
    s_expect_http(web, vendor, "/in.js", QUAMO_OK, "text/javascript");
    s_expect_http(web, vendor, "/sub/a.json", QUAMO_OK, "application/json");
    s_expect_http(web, vendor, "/vendor/three.module.js", QUAMO_OK, "text/javascript");
    s_expect_http(web, NULL, "/vendor/three.module.js", QUAMO_ERR_NOT_FOUND, NULL);
    s_expect_http(NULL, vendor, "/", QUAMO_ERR_NOT_FOUND, NULL);
    s_expect_http(web, vendor, "/missing.html", QUAMO_ERR_NOT_FOUND, NULL);
    s_expect_http(web, vendor, "/sub", QUAMO_ERR_NOT_FOUND, NULL);
    s_expect_http(web, vendor, "/big.txt", QUAMO_ERR_TOO_BIG, NULL);
    const char *refused[] = {"/../outside.txt",
                             "/sub/../../outside.txt",
                             "/vendor/../app.js",
                             "/./app.js",
                             "/.secret",
                             "/sub//a.json",
                             "/sub/",
                             "//app.js",
                             "/out.txt",
                             "/a%2e%2e",
                             "/a b",
                             "/a\\b",
                             "app.js",
                             "/vendor/"};
    for (size_t k = 0; k < sizeof refused / sizeof refused[0]; k++)
        s_expect_http(web, vendor, refused[k], QUAMO_ERR_INVALID, NULL);
    char longp[400] = "/";
    memset(longp + 1, 'a', 300);
    longp[301] = '\0';
    s_expect_http(web, vendor, longp, QUAMO_ERR_INVALID, NULL);
    check_remove_tree(root);
}

int main(void)
{
    test_parse_ok();
    test_parse_refused();
    test_output();
    test_http();
    return check_report();
}
