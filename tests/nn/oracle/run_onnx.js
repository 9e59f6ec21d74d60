#!/usr/bin/env node
// Test oracle: runs an ONNX model with ONNX Runtime (CPU) on inputs read from a safetensors
// file and writes every output to another safetensors file. Used only by tests/nn to produce
// reference outputs for the third-party XFeat / LighterGlue weights; never part of the product.
//
//   node run_onnx.js MODEL.onnx INPUTS.safetensors OUTPUTS.safetensors
'use strict';
const fs = require('fs');
const ort = require('onnxruntime-node');

const DTYPES = {
  F32: { ort: 'float32', array: Float32Array },
  I64: { ort: 'int64', array: BigInt64Array },
  I32: { ort: 'int32', array: Int32Array },
};

function readSafetensors(path) {
  const raw = fs.readFileSync(path);
  const headerLength = Number(raw.readBigUInt64LE(0));
  const header = JSON.parse(raw.subarray(8, 8 + headerLength).toString('utf8'));
  const base = 8 + headerLength;
  const tensors = {};
  for (const [name, info] of Object.entries(header)) {
    if (name === '__metadata__') continue;
    const kind = DTYPES[info.dtype];
    if (!kind) throw new Error(`${path}: tensor '${name}' has unsupported dtype ${info.dtype}`);
    const [begin, end] = info.data_offsets;
    const bytes = raw.subarray(base + begin, base + end);
    const copy = new Uint8Array(bytes.length);
    copy.set(bytes);
    tensors[name] = new ort.Tensor(kind.ort, new kind.array(copy.buffer), info.shape);
  }
  return tensors;
}

function writeSafetensors(path, tensors) {
  const header = {};
  const blobs = [];
  let offset = 0;
  for (const name of Object.keys(tensors).sort()) {
    const t = tensors[name];
    const dtype = Object.keys(DTYPES).find((k) => DTYPES[k].ort === t.type);
    if (!dtype) throw new Error(`output '${name}' has unsupported type ${t.type}`);
    const bytes = Buffer.from(t.data.buffer, t.data.byteOffset, t.data.byteLength);
    header[name] = { dtype, shape: t.dims.map(Number), data_offsets: [offset, offset + bytes.length] };
    blobs.push(bytes);
    offset += bytes.length;
  }
  let json = Buffer.from(JSON.stringify(header), 'utf8');
  const pad = (8 - (json.length % 8)) % 8;
  json = Buffer.concat([json, Buffer.alloc(pad, 0x20)]);
  const length = Buffer.alloc(8);
  length.writeBigUInt64LE(BigInt(json.length));
  const tmp = `${path}.tmp`;
  fs.writeFileSync(tmp, Buffer.concat([length, json, ...blobs]));
  fs.renameSync(tmp, path);
}

async function main() {
  const [model, inputs, outputs] = process.argv.slice(2);
  if (!outputs) {
    console.error('usage: node run_onnx.js MODEL.onnx INPUTS.safetensors OUTPUTS.safetensors');
    process.exit(2);
  }
  const session = await ort.InferenceSession.create(model, { executionProviders: ['cpu'] });
  const feeds = readSafetensors(inputs);
  const results = await session.run(feeds);
  writeSafetensors(outputs, results);
}

main().catch((e) => {
  console.error(`run_onnx: ${e.message}`);
  process.exit(1);
});
