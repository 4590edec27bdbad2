// Reads sedof MCAP files with @mcap/core, the TypeScript MCAP library the Foxglove app
// itself uses: the indexed reader (summary, chunk indexes, every message, CRCs checked)
// and the streaming reader (every record in file order). Not run in CI (it needs Node);
// see docs/foxglove.md ("Checked with Foxglove's own reader").
//
//   (mkdir -p /tmp/mcap-ts && cd /tmp/mcap-ts && npm install @mcap/core fzstd lz4js)
//   NODE_PATH=/tmp/mcap-ts/node_modules node docs/foxglove/check-with-mcap-core.js run.mcap
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const fs = require("fs");
const fzstd = require("fzstd");
const lz4 = require("lz4js");
const decompressHandlers = {
  zstd: (buf, size) => fzstd.decompress(buf, new Uint8Array(Number(size))),
  lz4: (buf, size) => lz4.decompress(buf, Number(size)),
};
async function main(path) {
  const data = fs.readFileSync(path);
  const readable = { size: async () => BigInt(data.length), read: async (off, len) => data.subarray(Number(off), Number(off + len)) };
  const r = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  let n = 0, bad = 0;
  for await (const m of r.readMessages({ validateCrcs: true })) { n++; try { JSON.parse(Buffer.from(m.data).toString()); } catch (e) { bad++; } }
  const st = r.statistics;
  console.log(path, "indexed:", n, "messages, stats", st.messageCount, "chunks", r.chunkIndexes.length, "channels", r.channelsById.size, "schemas", r.schemasById.size, "metadata idx", r.metadataIndexes.length, "attachments", r.attachmentIndexes.length, "bad json", bad);
  const s = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  s.append(data);
  let rec, counts = {};
  while ((rec = s.nextRecord())) counts[rec.type] = (counts[rec.type] || 0) + 1;
  console.log("  stream reader:", JSON.stringify(counts), "done:", s.done());
}
(async () => { for (const p of process.argv.slice(2)) await main(p); })().catch((e) => { console.error("FAIL", e); process.exit(1); });
