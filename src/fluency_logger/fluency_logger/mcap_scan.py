"""Fast, defensive access to the messages of an MCAP file, one decompressed chunk at a time.

Two ways through a file (MCAP specification, https://mcap.dev/spec):

- **indexed** (a complete file): the summary section gives schemas, channels, metadata indexes and one chunk
  index per chunk; each chunk index points at the chunk's message-index records, which list
  ``(log_time, offset)`` of every message of one channel in the chunk. Those are parsed with numpy
  (``np.frombuffer``), so a chunk's messages are located without a Python loop per message;
- **linear** (no summary, e.g. the recorder was killed): records are scanned from the start; chunk contents
  are walked record by record; the scan stops cleanly at the first incomplete record, so every complete
  chunk is available (``truncated`` is then True).

Chunks are decompressed (zstd or lz4) and their CRC checked when present. Anything that does not parse
raises :class:`BagError` with the offset; nothing is ever written.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Metadata, Schema

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_METADATA = 0x0C
OP_METADATA_INDEX = 0x0D
OP_DATA_END = 0x0F
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4
MESSAGE_DATA_OFFSET = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log time, publish time
_U64 = struct.Struct("<Q")
_U32 = struct.Struct("<I")
_U16 = struct.Struct("<H")
_MESSAGE_INDEX_DTYPE = np.dtype([("log_time", "<u8"), ("offset", "<u8")])


class BagError(ValueError):
    """A bag is missing, empty, truncated or corrupt (the message says which, and where)."""


@dataclass
class ChunkMessages:
    """The decompressed records of one chunk and, per channel, where its messages are.

    ``offsets[channel_id]`` are record start offsets into ``data`` (uint64), ``log_times`` the matching log
    times [ns]; both in record order. A message's payload starts at ``offset + MESSAGE_DATA_OFFSET``.
    """

    data: bytes
    offsets: dict[int, np.ndarray] = field(default_factory=dict)
    log_times: dict[int, np.ndarray] = field(default_factory=dict)

    def array(self) -> np.ndarray:
        return np.frombuffer(self.data, dtype=np.uint8)

    def payload_bounds(self, channel_id: int) -> tuple[np.ndarray, np.ndarray]:
        """(start, size) of the serialized message of every message of a channel, int64 arrays."""
        offsets = self.offsets.get(channel_id)
        if offsets is None or offsets.size == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        buf = self.array()
        starts = offsets.astype(np.int64)
        if np.any(starts + MESSAGE_DATA_OFFSET > buf.size):
            raise BagError("message index points outside its chunk")
        length_bytes = buf[starts[:, None] + 1 + np.arange(8)]
        lengths = length_bytes.copy().view("<u8").reshape(-1).astype(np.int64)
        sizes = lengths - (MESSAGE_DATA_OFFSET - 9)
        if np.any(sizes < 0) or np.any(starts + MESSAGE_DATA_OFFSET + sizes > buf.size):
            raise BagError("corrupt message record in chunk")
        return starts + MESSAGE_DATA_OFFSET, sizes

    def payloads(self, channel_id: int) -> list[bytes]:
        """Serialized messages of one channel, in record order."""
        starts, sizes = self.payload_bounds(channel_id)
        data = self.data
        return [data[s : s + n] for s, n in zip(starts.tolist(), sizes.tolist(), strict=True)]


def _decompress(compression: str, payload: bytes, uncompressed_size: int) -> bytes:
    if compression == "":
        return payload
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(payload, max_output_size=max(uncompressed_size, 1))
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(payload)
    raise BagError(f"unsupported chunk compression {compression!r}")


def _read_record_body(stream_type, body: memoryview):
    return stream_type.read(ReadDataStream(io.BytesIO(bytes(body))))


class McapScanner:
    """Read-only view of one MCAP file (see module docstring). ``schemas``, ``channels`` and ``metadata``
    are complete after construction for an indexed file, and after :meth:`chunks` for a linear one."""

    def __init__(self, path: str | Path, *, validate_crcs: bool = True):
        self.path = Path(path)
        try:
            self._data = self.path.read_bytes()
        except OSError as err:
            raise BagError(f"cannot read {self.path}: {err}") from err
        self._view = memoryview(self._data)
        self.validate_crcs = validate_crcs
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: list[Metadata] = []
        self.profile = ""
        self.truncated = False
        self.indexed = False
        self._chunk_index: list[tuple[int, dict[int, int]]] = []
        self._check_start()
        self._read_summary()

    # -- structure ----------------------------------------------------------------------------------------
    def _check_start(self) -> None:
        data = self._data
        if len(data) == 0:
            raise BagError(f"{self.path} is empty (0 bytes)")
        if len(data) < len(MAGIC) or data[: len(MAGIC)] != MAGIC:
            raise BagError(f"{self.path} is not an MCAP file (bad magic)")
        pos = len(MAGIC)
        if len(data) < pos + 9 or data[pos] != OP_HEADER:
            raise BagError(f"{self.path} is truncated: no MCAP header record")
        length = _U64.unpack_from(data, pos + 1)[0]
        body = self._view[pos + 9 : pos + 9 + length]
        if len(body) != length:
            raise BagError(f"{self.path} is truncated inside the MCAP header")
        stream = ReadDataStream(io.BytesIO(bytes(body)))
        self.profile = stream.read_prefixed_string()

    def _record(self, offset: int, expected_opcode: int | None = None) -> tuple[int, memoryview]:
        data = self._data
        if offset < 0 or offset + 9 > len(data):
            raise BagError(f"{self.path}: record offset {offset} outside the file")
        opcode = data[offset]
        length = _U64.unpack_from(data, offset + 1)[0]
        end = offset + 9 + length
        if end > len(data):
            raise BagError(f"{self.path}: record at {offset} runs past the end of the file")
        if expected_opcode is not None and opcode != expected_opcode:
            raise BagError(
                f"{self.path}: expected record 0x{expected_opcode:02x} at {offset}, got 0x{opcode:02x}"
            )
        return opcode, self._view[offset + 9 : end]

    def _read_summary(self) -> None:
        data = self._data
        if len(data) < 2 * len(MAGIC) + FOOTER_RECORD_SIZE or data[-len(MAGIC) :] != MAGIC:
            self.truncated = True  # no footer: the writer did not finish (crash) -> linear scan
            return
        footer_at = len(data) - len(MAGIC) - FOOTER_RECORD_SIZE
        opcode, body = self._record(footer_at)
        if opcode != OP_FOOTER or len(body) != FOOTER_RECORD_SIZE - 9:
            raise BagError(f"{self.path}: corrupt MCAP footer")
        summary_start = _U64.unpack_from(body, 0)[0]
        if summary_start == 0:
            return  # valid file without summary: linear scan, not truncated
        pos = summary_start
        chunk_index: list[tuple[int, dict[int, int]]] = []
        metadata_offsets: list[int] = []
        try:
            while pos < footer_at:
                opcode, body = self._record(pos)
                if opcode in (OP_SCHEMA, OP_CHANNEL):
                    self._add_definition(opcode, body)
                elif opcode == OP_CHUNK_INDEX:
                    chunk_index.append(self._parse_chunk_index(body))
                elif opcode == OP_METADATA_INDEX:
                    metadata_offsets.append(_U64.unpack_from(body, 0)[0])
                pos += 9 + len(body)
            for offset in metadata_offsets:
                self.metadata.append(_read_record_body(Metadata, self._record(offset, OP_METADATA)[1]))
        except BagError:
            raise
        except Exception as err:  # malformed strings, maps, ...
            raise BagError(f"{self.path}: corrupt MCAP summary ({err})") from err
        if chunk_index and all(offsets for _, offsets in chunk_index):
            self._chunk_index = sorted(chunk_index)
            self.indexed = True

    def _add_definition(self, opcode: int, body: memoryview) -> None:
        """Keep a Schema (``OP_SCHEMA``) or Channel (``OP_CHANNEL``) record by its id."""
        if opcode == OP_SCHEMA:
            schema = _read_record_body(Schema, body)
            self.schemas[schema.id] = schema
        else:
            channel = _read_record_body(Channel, body)
            self.channels[channel.id] = channel

    @staticmethod
    def _parse_chunk_index(body: memoryview) -> tuple[int, dict[int, int]]:
        # message_start_time, message_end_time, chunk_start_offset, chunk_length, then the offsets map
        chunk_start = _U64.unpack_from(body, 16)[0]
        map_len = _U32.unpack_from(body, 32)[0]
        entries = np.frombuffer(
            body, dtype=np.dtype([("ch", "<u2"), ("off", "<u8")]), count=map_len // 10, offset=36
        )
        return chunk_start, {int(c): int(o) for c, o in zip(entries["ch"], entries["off"], strict=True)}

    # -- chunks -------------------------------------------------------------------------------------------
    def _chunk_data(self, body: memoryview, offset: int) -> bytes:
        try:
            uncompressed_size = _U64.unpack_from(body, 16)[0]
            crc = _U32.unpack_from(body, 24)[0]
            clen = _U32.unpack_from(body, 28)[0]
            compression = bytes(body[32 : 32 + clen]).decode("utf-8")
            rpos = 32 + clen
            rlen = _U64.unpack_from(body, rpos)[0]
            payload = bytes(body[rpos + 8 : rpos + 8 + rlen])
            if len(payload) != rlen:
                raise BagError(f"{self.path}: chunk at {offset} is cut short")
            records = _decompress(compression, payload, uncompressed_size)
        except BagError:
            raise
        except Exception as err:
            raise BagError(f"{self.path}: corrupt chunk at offset {offset} ({err})") from err
        if len(records) != uncompressed_size:
            raise BagError(f"{self.path}: chunk at {offset} decompresses to a wrong size")
        if self.validate_crcs and crc != 0 and zlib.crc32(records) != crc:
            raise BagError(f"{self.path}: CRC mismatch in chunk at offset {offset} (corrupt file)")
        return records

    def _message_index(self, offset: int) -> tuple[int, np.ndarray]:
        _, body = self._record(offset, OP_MESSAGE_INDEX)
        channel_id = _U16.unpack_from(body, 0)[0]
        nbytes = _U32.unpack_from(body, 2)[0]
        if 6 + nbytes > len(body) or nbytes % 16:
            raise BagError(f"{self.path}: corrupt message index at {offset}")
        return channel_id, np.frombuffer(body, dtype=_MESSAGE_INDEX_DTYPE, count=nbytes // 16, offset=6)

    def chunks(self, topics: Iterable[str] | None = None) -> Iterator[ChunkMessages]:
        """Yield the chunks (decompressed) that hold messages of the wanted topics (all if None).

        In a linear scan, channels are only known as their records come, so the filter is applied per
        message; the keys of ``offsets`` are channel ids (see :attr:`channels`).
        """
        wanted = None if topics is None else frozenset(topics)
        if self.indexed:
            yield from self._indexed_chunks(wanted)
        else:
            yield from self._linear_chunks(wanted)

    def _wants(self, wanted: frozenset[str] | None, channel_id: int) -> bool:
        if wanted is None:
            return True
        channel = self.channels.get(channel_id)
        if channel is None:
            raise BagError(f"{self.path}: message on channel {channel_id} before its channel record")
        return channel.topic in wanted

    def _indexed_chunks(self, wanted: frozenset[str] | None) -> Iterator[ChunkMessages]:
        for chunk_start, index_offsets in self._chunk_index:
            channels = [c for c in index_offsets if self._wants(wanted, c)]
            if not channels:
                continue
            _, body = self._record(chunk_start, OP_CHUNK)
            out = ChunkMessages(data=self._chunk_data(body, chunk_start))
            for channel_id in channels:
                got, entries = self._message_index(index_offsets[channel_id])
                if got != channel_id:
                    raise BagError(f"{self.path}: message index of channel {got} where {channel_id} expected")
                out.offsets[channel_id] = entries["offset"].astype(np.uint64)
                out.log_times[channel_id] = entries["log_time"].astype(np.uint64)
            yield out

    def _scan_records(self, records: bytes, out: ChunkMessages, wanted: frozenset[str] | None) -> None:
        """Walk the records of a chunk: schemas and channels are kept, message positions collected."""
        offsets: dict[int, list[int]] = {}
        times: dict[int, list[int]] = {}
        keep: dict[int, bool] = {}
        pos, end = 0, len(records)
        view = memoryview(records)
        unpack_u64 = _U64.unpack_from
        unpack_u16 = _U16.unpack_from
        while pos + 9 <= end:
            opcode = records[pos]
            length = unpack_u64(records, pos + 1)[0]
            if pos + 9 + length > end:
                raise BagError(f"{self.path}: record runs past the end of its chunk")
            if opcode == OP_MESSAGE:
                channel_id = unpack_u16(records, pos + 9)[0]
                wanted_here = keep.get(channel_id)
                if wanted_here is None:
                    wanted_here = keep[channel_id] = self._wants(wanted, channel_id)
                if wanted_here:
                    offsets.setdefault(channel_id, []).append(pos)
                    times.setdefault(channel_id, []).append(unpack_u64(records, pos + 15)[0])
            elif opcode == OP_SCHEMA:
                schema = _read_record_body(Schema, view[pos + 9 : pos + 9 + length])
                self.schemas[schema.id] = schema
            elif opcode == OP_CHANNEL:
                channel = _read_record_body(Channel, view[pos + 9 : pos + 9 + length])
                self.channels[channel.id] = channel
            pos += 9 + length
        for channel_id, offs in offsets.items():
            out.offsets[channel_id] = np.asarray(offs, dtype=np.uint64)
            out.log_times[channel_id] = np.asarray(times[channel_id], dtype=np.uint64)

    def _linear_chunks(self, wanted: frozenset[str] | None) -> Iterator[ChunkMessages]:
        data = self._data
        pos = len(MAGIC)
        loose = bytearray()  # messages written outside chunks
        while True:
            if pos + 9 > len(data):
                self.truncated = True
                break
            opcode = data[pos]
            length = _U64.unpack_from(data, pos + 1)[0]
            end = pos + 9 + length
            if end > len(data):
                self.truncated = True  # the last record was being written when the writer stopped
                break
            body = self._view[pos + 9 : end]
            try:
                if opcode == OP_CHUNK:
                    out = ChunkMessages(data=self._chunk_data(body, pos))
                    self._scan_records(out.data, out, wanted)
                    if out.offsets:
                        yield out
                elif opcode == OP_MESSAGE:
                    loose += data[pos:end]
                elif opcode in (OP_SCHEMA, OP_CHANNEL):
                    self._add_definition(opcode, body)
                elif opcode == OP_METADATA:
                    self.metadata.append(_read_record_body(Metadata, body))
                elif opcode == OP_FOOTER:
                    break
            except BagError:
                raise
            except Exception as err:
                raise BagError(f"{self.path}: corrupt record 0x{opcode:02x} at offset {pos} ({err})") from err
            pos = end
        if loose:
            out = ChunkMessages(data=bytes(loose))
            self._scan_records(out.data, out, wanted)
            if out.offsets:
                yield out

    def message_counts(self) -> dict[int, int]:
        """Messages per channel id from the message indexes (indexed files only)."""
        counts = {channel_id: 0 for channel_id in self.channels}
        for _, index_offsets in self._chunk_index:
            for channel_id, offset in index_offsets.items():
                counts[channel_id] = counts.get(channel_id, 0) + int(self._message_index(offset)[1].size)
        return counts

    def metadata_dict(self, name: str) -> dict[str, str]:
        """Merged key/values of every metadata record with that name (later records win)."""
        merged: dict[str, str] = {}
        for record in self.metadata:
            if record.name == name:
                merged.update(record.metadata)
        return merged
