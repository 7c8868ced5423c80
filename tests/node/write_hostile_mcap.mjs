// Writes an MCAP file with the independent TypeScript writer (@mcap/core) whose header,
// schema, channel and chunk strings hold terminal escapes (ESC, BEL, CR, DEL) and one very long
// topic: what a foreign or hostile writer can put in a log that quamo-log info then prints.
//
//   node write_hostile_mcap.mjs FILE.mcap
import { McapWriter } from "@mcap/core";
import { FileHandleWritable } from "@mcap/nodejs";
import { open } from "node:fs/promises";

const file = process.argv[2];
const esc = "\x1b[2J\x1b]0;owned\x07\r\x7f";
const handle = await open(file, "w");
const writer = new McapWriter({ writable: new FileHandleWritable(handle), useChunks: true });
await writer.start({ library: "lib" + esc, profile: "prof" + esc });
const schemaId = await writer.registerSchema({ name: "type" + esc, encoding: "protobuf", data: new Uint8Array() });
for (const topic of ["pose/" + esc, "t/" + "A".repeat(2000)]) {
  const channelId = await writer.registerChannel({
    topic, schemaId, messageEncoding: "enc" + esc, metadata: new Map(),
  });
  await writer.addMessage({ channelId, sequence: 0, logTime: 1n, publishTime: 1n, data: new Uint8Array([8, 1]) });
}
await writer.end();
await handle.close();
