//! [`RecordFile`]: the file under the recorder's `mcap::Writer`. Between
//! flushes nothing reaches the disk; at a flush the disk receives whole
//! records only, and the file on disk is always a complete MCAP file.
//!
//! Why: the mcap crate's writer (0.26, `ChunkWriter`) starts a chunk by
//! writing its header with placeholder lengths (`u64::MAX`), streams the
//! compressed chunk after it, and only when the chunk is closed seeks back
//! to write the real header, then seeks to the end and appends the
//! chunk's message indexes. Written straight to a file (through a
//! `BufWriter`), a process killed in between leaves a placeholder header
//! and half a compression stream at the end, and standard readers (Python's
//! `mcap`, which also needs a footer to yield anything in log-time order)
//! read nothing.
//!
//! How: everything written since the last commit stays in memory (with
//! seeks inside it). [`Write::flush`] — which `mcap::Writer::flush` calls
//! right after closing the current chunk — commits the longest prefix of
//! that buffer that is a sequence of complete records, followed by a
//! *provisional end*: a `DataEnd` record (no CRC), a `Footer` without
//! summary and the closing magic, in one write at the end of the committed
//! data. The next commit overwrites the provisional end with the next
//! records and a new provisional end. The writer's own end (`DataEnd`,
//! summary, `Footer`, magic), written by `mcap::Writer::finish`, is
//! committed only once complete, and then replaces the provisional end for
//! good. Until then a `DataEnd` is never committed, so a reader never sees
//! two. A chunk still carrying its placeholder length is never complete, so
//! no flush, whenever it is called, can commit one.
//!
//! Memory: the buffer holds what was written since the last flush (the
//! recorder flushes at least every `flush_interval` simulated seconds, and
//! the writer closes chunks at `chunk_size`).

use mcap::records::op;
use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};

/// Bytes of the provisional end: `DataEnd` (opcode, length 4, CRC 0 = none),
/// `Footer` (opcode, length 20, summary start 0 = no summary, summary offset
/// start 0, summary CRC 0), then the magic.
const PROVISIONAL_END: [u8; 50] = provisional_end();

const fn provisional_end() -> [u8; 50] {
    let mut bytes = [0u8; 50];
    bytes[0] = op::DATA_END;
    bytes[1] = 4; // length 4, little-endian u64; CRC bytes 9..13 stay 0
    bytes[13] = op::FOOTER;
    bytes[14] = 20; // length 20; the three fields (bytes 22..42) stay 0
    let mut i = 0;
    while i < 8 {
        bytes[42 + i] = mcap::MAGIC[i];
        i += 1;
    }
    bytes
}

/// A file that receives only whole MCAP records, at flushes (see the module
/// documentation).
#[derive(Debug)]
pub(crate) struct RecordFile {
    file: File,
    /// Length of the stream on disk, not counting the provisional end.
    committed: u64,
    /// The stream from `committed` on, not yet on disk.
    pending: Vec<u8>,
    /// Stream position of the next write.
    position: u64,
    /// Length of the file on disk (committed data and provisional end).
    on_disk: u64,
    /// The writer's own end (footer and magic) is on disk: nothing may follow.
    closed: bool,
}

impl RecordFile {
    /// Wraps an empty file opened for writing.
    pub(crate) fn new(file: File) -> Self {
        RecordFile {
            file,
            committed: 0,
            pending: Vec::new(),
            position: 0,
            on_disk: 0,
            closed: false,
        }
    }

    /// Writes the complete records among the pending bytes to the file,
    /// then the provisional end unless the writer's own end is among them.
    fn commit(&mut self) -> io::Result<()> {
        if self.closed {
            return Ok(());
        }
        let (length, closes) = complete_prefix(&self.pending, self.committed == 0);
        if length == 0 {
            return Ok(()); // nothing new (the provisional end is in place)
        }
        let tail: &[u8] = if closes { &[] } else { &PROVISIONAL_END };
        // One write of the records and the end that follows them: a reader
        // of the file never sees the records without an end.
        self.pending
            .splice(length..length, tail.iter().copied())
            .for_each(drop);
        let write_length = length + tail.len();
        let written = self
            .file
            .seek(SeekFrom::Start(self.committed))
            .and_then(|_| self.file.write_all(&self.pending[..write_length]));
        if let Err(error) = written {
            self.pending.drain(length..write_length);
            return Err(error);
        }
        self.pending.drain(..write_length);
        self.committed += length as u64;
        let end = self.committed + tail.len() as u64;
        if end < self.on_disk {
            // Only if the writer's end is shorter than the provisional one
            // it replaces (it never is: it holds that one's two records).
            self.file.set_len(end)?;
        }
        self.on_disk = end;
        self.closed = closes;
        Ok(())
    }
}

/// The length of the longest prefix of `bytes` (which starts with the
/// file's magic if `at_start`) that may be committed: whole records, up to
/// but excluding a `DataEnd`, or everything through the `Footer` and the
/// closing magic (then `true`: the file is closed).
fn complete_prefix(bytes: &[u8], at_start: bool) -> (usize, bool) {
    let mut at = 0usize;
    if at_start {
        if bytes.len() < mcap::MAGIC.len() || &bytes[..mcap::MAGIC.len()] != mcap::MAGIC {
            return (0, false);
        }
        at = mcap::MAGIC.len();
    }
    let mut before_data_end = None;
    while let Some(head) = bytes.get(at..at + 9) {
        let opcode = head[0];
        let mut length = [0u8; 8];
        length.copy_from_slice(&head[1..]);
        let length = u64::from_le_bytes(length);
        let end = u64::try_from(at + 9)
            .ok()
            .and_then(|start| start.checked_add(length))
            .and_then(|end| usize::try_from(end).ok());
        let Some(end) = end.filter(|&end| end <= bytes.len()) else {
            break; // incomplete, or a placeholder length
        };
        if opcode == op::DATA_END && before_data_end.is_none() {
            before_data_end = Some(at);
        }
        at = end;
        if opcode == op::FOOTER {
            let magic_end = at + mcap::MAGIC.len();
            if bytes.get(at..magic_end) == Some(mcap::MAGIC) {
                return (magic_end, true);
            }
            break;
        }
    }
    (before_data_end.unwrap_or(at), false)
}

impl Write for RecordFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.closed {
            return Err(io::Error::other("write after the MCAP file was closed"));
        }
        let offset = self
            .position
            .checked_sub(self.committed)
            .and_then(|offset| usize::try_from(offset).ok())
            .ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "write into the part of the MCAP file already committed",
                )
            })?;
        if offset > self.pending.len() {
            self.pending.resize(offset, 0);
        }
        let overlap = buf.len().min(self.pending.len() - offset);
        self.pending[offset..offset + overlap].copy_from_slice(&buf[..overlap]);
        self.pending.extend_from_slice(&buf[overlap..]);
        self.position += buf.len() as u64;
        Ok(buf.len())
    }

    /// Commits the complete records (see [`RecordFile`]).
    fn flush(&mut self) -> io::Result<()> {
        self.commit()?;
        self.file.flush()
    }
}

impl Seek for RecordFile {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        let end = self.committed + self.pending.len() as u64;
        let target = match to {
            SeekFrom::Start(n) => Some(n),
            SeekFrom::End(d) => end.checked_add_signed(d),
            SeekFrom::Current(d) => self.position.checked_add_signed(d),
        };
        let target = target.ok_or_else(|| {
            io::Error::new(io::ErrorKind::InvalidInput, "seek before the file start")
        })?;
        self.position = target;
        Ok(target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::io::Cursor;

    fn temp_file(name: &str) -> (std::path::PathBuf, File) {
        let path = std::env::temp_dir().join(format!(
            "pnf-record-file-{}-{name}.mcap",
            std::process::id()
        ));
        let file = File::create(&path).expect("create");
        (path, file)
    }

    /// Writes the same small log (two chunks closed by size, a flush, a
    /// metadata record, an attachment) through `writer`.
    fn write_log<W: Write + Seek>(writer: W) -> W {
        let mut writer = mcap::WriteOptions::new()
            .chunk_size(Some(2048))
            .compression(Some(mcap::Compression::Lz4))
            .create(writer)
            .expect("writer");
        let schema = writer.add_schema("s", "jsonschema", b"{}").expect("schema");
        let channel = writer
            .add_channel(schema, "/t", "json", &BTreeMap::new())
            .expect("channel");
        for i in 0..400u32 {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i,
                log_time: u64::from(i) * 1000,
                publish_time: u64::from(i) * 1000,
            };
            let data = format!(
                "{{\"i\": {i}, \"pad\": \"{}\"}}",
                "x".repeat((i % 37) as usize)
            );
            writer
                .write_to_known_channel(&header, data.as_bytes())
                .expect("message");
            if i == 200 {
                writer.flush().expect("flush");
                writer
                    .write_metadata(&mcap::records::Metadata {
                        name: "m".into(),
                        metadata: BTreeMap::from([("k".into(), "v".into())]),
                    })
                    .expect("metadata");
                writer
                    .attach(&mcap::Attachment {
                        log_time: 1,
                        create_time: 2,
                        name: "a.txt".into(),
                        media_type: "text/plain".into(),
                        data: std::borrow::Cow::Borrowed(b"attached"),
                    })
                    .expect("attach");
            }
        }
        writer.finish().expect("finish");
        writer.into_inner()
    }

    // Guards "a finished file is unchanged": the bytes a finished writer
    // leaves through a RecordFile equal, byte for byte, those it writes
    // into memory (summary, indexes, CRCs and footer included).
    #[test]
    fn finished_file_is_byte_identical_to_an_in_memory_write() {
        let expected = write_log(Cursor::new(Vec::new())).into_inner();
        let (path, file) = temp_file("identical");
        drop(write_log(RecordFile::new(file)));
        let on_disk = std::fs::read(&path).expect("read");
        std::fs::remove_file(&path).expect("cleanup");
        assert_eq!(on_disk.len(), expected.len());
        assert!(on_disk == expected, "bytes differ");
    }

    // Guards the provisional end: its bytes are a DataEnd and a Footer with
    // no summary, as the mcap crate parses them.
    #[test]
    fn provisional_end_parses_as_data_end_and_empty_footer() {
        let data_end = mcap::parse_record(PROVISIONAL_END[0], &PROVISIONAL_END[9..13]);
        assert!(matches!(
            data_end,
            Ok(mcap::records::Record::DataEnd(mcap::records::DataEnd {
                data_section_crc: 0
            }))
        ));
        let footer = mcap::parse_record(PROVISIONAL_END[13], &PROVISIONAL_END[22..42]);
        match footer {
            Ok(mcap::records::Record::Footer(footer)) => {
                assert_eq!(
                    (
                        footer.summary_start,
                        footer.summary_offset_start,
                        footer.summary_crc
                    ),
                    (0, 0, 0)
                );
            }
            other => panic!("not a footer: {other:?}"),
        }
        assert_eq!(&PROVISIONAL_END[42..], mcap::MAGIC);
    }

    // Guards the commit rule on hand-made bytes: a placeholder length or a
    // half record is never committed, a DataEnd only with the whole end.
    #[test]
    fn complete_prefix_stops_at_incomplete_records_and_data_end() {
        let record = |opcode: u8, body: &[u8]| {
            let mut bytes = vec![opcode];
            bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
            bytes.extend_from_slice(body);
            bytes
        };
        let message = record(op::MESSAGE, &[7; 30]);
        let mut bytes = mcap::MAGIC.to_vec();
        bytes.extend(&message);
        assert_eq!(complete_prefix(&bytes, true), (8 + 39, false));
        assert_eq!(complete_prefix(&bytes[..20], true), (8, false));
        assert_eq!(complete_prefix(&bytes[..5], true), (0, false));
        // A chunk with the writer's placeholder length.
        let mut placeholder = vec![op::CHUNK];
        placeholder.extend_from_slice(&u64::MAX.to_le_bytes());
        placeholder.extend_from_slice(&[0; 100]);
        let mut with_chunk = message.clone();
        with_chunk.extend(&placeholder);
        assert_eq!(complete_prefix(&with_chunk, false), (39, false));
        // The writer's end: held back until the magic is there.
        let mut end = message.clone();
        end.extend(record(op::DATA_END, &[1, 2, 3, 4]));
        end.extend(record(op::STATISTICS, &[0; 10]));
        end.extend(record(op::FOOTER, &[0; 20]));
        assert_eq!(complete_prefix(&end, false), (39, false));
        end.extend_from_slice(mcap::MAGIC);
        assert_eq!(complete_prefix(&end, false), (end.len(), true));
    }
}
