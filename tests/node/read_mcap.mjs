// Reads an MCAP file written by quamo with the independent TypeScript reader (@mcap/core) in
// both modes, McapIndexedReader (footer, summary, chunk indexes) and McapStreamReader (record by
// record), decodes every message with protobufjs from the Schema's FileDescriptorSet, and
// checks what it can.
//
//   node read_mcap.mjs FILE.mcap [--sample N] [--count N] [--topic-count TOPIC=N ...]
//
// --sample N: the file is quamo-mcap-sample output with N messages; every field is checked.
// --count N: total message count expected. Prints one summary line; exits 1 on any mismatch.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import { open, readFile } from "node:fs/promises";

const args = process.argv.slice(2);
const file = args[0];
let sample = -1;
let expectCount = -1;
const topicCounts = new Map();
for (let i = 1; i < args.length; i++) {
  if (args[i] === "--sample") sample = Number(args[++i]);
  else if (args[i] === "--count") expectCount = Number(args[++i]);
  else if (args[i] === "--topic-count") {
    const [t, n] = args[++i].split("=");
    topicCounts.set(t, Number(n));
  } else {
    console.error(`read_mcap.mjs: unknown argument ${args[i]}`);
    process.exit(2);
  }
}
if (sample >= 0) expectCount = sample;

const failures = [];
function check(cond, what) {
  if (!cond) failures.push(what);
}

// One protobufjs Type per schema id, built from the embedded FileDescriptorSet.
const typeCache = new Map();
function decoderFor(schema) {
  if (typeCache.has(schema.id)) return typeCache.get(schema.id);
  check(schema.encoding === "protobuf", `schema ${schema.name}: encoding ${schema.encoding}`);
  const set = descriptor.FileDescriptorSet.decode(schema.data);
  const root = protobuf.Root.fromDescriptor(set);
  const type = root.lookupType(schema.name);
  typeCache.set(schema.id, type);
  return type;
}

function checkSample(obj, seq, logTime, topic) {
  const k = seq;
  const want = {
    seq: k,
    stampNs: 1000000000n + BigInt(k) * 1000000n,
    values: [k * 0.5, -k, k / 3],
    text: `msg ${k}`,
  };
  const o = obj;
  const ok =
    (o.seq ?? 0) === want.seq &&
    BigInt((o.stamp_ns ?? o.stampNs ?? 0).toString()) === want.stampNs &&
    o.values.length === 3 &&
    o.values.every((v, i) => v === want.values[i]) &&
    o.text === want.text &&
    logTime === want.stampNs &&
    topic === (k % 2 ? "sample/b" : "sample/a");
  if (!ok && failures.length < 5) failures.push(`sample ${k} mismatch: ${JSON.stringify(o)}`);
}

function decodeAll(kind, messages, channels, schemas) {
  let n = 0;
  let lastTime = -1n;
  const perTopic = new Map();
  const seen = new Set();
  for (const m of messages) {
    const ch = channels.get(m.channelId);
    check(ch !== undefined, `${kind}: message on unknown channel ${m.channelId}`);
    if (!ch) continue;
    check(ch.messageEncoding === "protobuf", `${kind}: channel ${ch.topic} encoding ${ch.messageEncoding}`);
    const schema = schemas.get(ch.schemaId);
    check(schema !== undefined, `${kind}: channel ${ch.topic} has no schema ${ch.schemaId}`);
    if (!schema) continue;
    const type = decoderFor(schema);
    const obj = type.toObject(type.decode(m.data), { longs: String, defaults: true });
    if (kind === "indexed") {
      check(m.logTime >= lastTime, `${kind}: log time went back at ${m.logTime}`);
      lastTime = m.logTime;
    }
    if (sample >= 0) {
      checkSample(obj, m.sequence, m.logTime, ch.topic);
      check(!seen.has(m.sequence), `${kind}: sequence ${m.sequence} twice`);
      seen.add(m.sequence);
    }
    perTopic.set(ch.topic, (perTopic.get(ch.topic) ?? 0) + 1);
    n++;
  }
  if (expectCount >= 0) check(n === expectCount, `${kind}: ${n} messages, expected ${expectCount}`);
  for (const [t, c] of topicCounts) check((perTopic.get(t) ?? 0) === c, `${kind}: topic ${t}: ${perTopic.get(t) ?? 0}, expected ${c}`);
  return { n, perTopic };
}

const decompressHandlers = await loadDecompressHandlers();

// --- indexed ---
const handle = await open(file, "r");
const indexed = await McapIndexedReader.Initialize({
  readable: new FileHandleReadable(handle),
  decompressHandlers,
});
check(indexed.chunkIndexes.length >= 1, "indexed: no chunk indexes");
check(indexed.statistics !== undefined, "indexed: no Statistics");
check(indexed.header.profile === "", `indexed: profile ${indexed.header.profile}`);
const indexedMessages = [];
for await (const m of indexed.readMessages()) indexedMessages.push(m);
const ires = decodeAll("indexed", indexedMessages, indexed.channelsById, indexed.schemasById);
check(BigInt(ires.n) === indexed.statistics.messageCount, `indexed: statistics say ${indexed.statistics.messageCount}, read ${ires.n}`);
await handle.close();

// --- stream, fed in 4 KiB pieces ---
const bytes = await readFile(file);
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
const channels = new Map();
const schemas = new Map();
const streamMessages = [];
const kinds = new Map();
let sawDataEnd = false;
let sawFooter = false;
for (let at = 0; at < bytes.length; at += 4096) {
  stream.append(bytes.subarray(at, Math.min(at + 4096, bytes.length)));
  let rec;
  while ((rec = stream.nextRecord())) {
    kinds.set(rec.type, (kinds.get(rec.type) ?? 0) + 1);
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") channels.set(rec.id, rec);
    else if (rec.type === "Message") streamMessages.push(rec);
    else if (rec.type === "DataEnd") sawDataEnd = true;
    else if (rec.type === "Footer") sawFooter = true;
  }
}
check(stream.done(), "stream: reader not done at end of file");
check(sawDataEnd && sawFooter, "stream: DataEnd or Footer missing");
check((kinds.get("MessageIndex") ?? 0) >= 1, "stream: no MessageIndex records");
const sres = decodeAll("stream", streamMessages, channels, schemas);

const topics = [...ires.perTopic.entries()].map(([t, c]) => `${t}=${c}`).join(",");
if (failures.length) {
  console.error(`FAIL ${file}:\n  ${failures.slice(0, 10).join("\n  ")}`);
  process.exit(1);
}
console.log(
  `ok ${file}: indexed ${ires.n} messages in ${indexed.chunkIndexes.length} chunks, stream ${sres.n}; topics ${topics}; records ${JSON.stringify(Object.fromEntries(kinds))}`,
);
