//! Every message of an MCAP file in file order, through the `mcap` crate's sans-io linear reader with
//! a bound on every record's length.
//!
//! `mcap::MessageStream` reads the records inside a chunk with no length limit: a damaged or hostile
//! file whose chunk holds a record declaring 4·10¹⁸ bytes makes it reserve that much, and the process
//! aborts on the allocation, which no error handling can catch (found by fuzzing the `log` target,
//! issue 17). The linear reader checks each record's declared length, a chunk's uncompressed size
//! included, against [`record_limit`] before it reserves anything; a record past it ends the read as
//! damage, everything before it kept.

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;

/// The most a chunk may expand its compressed bytes: LZ4 expands at most 255-fold, and zstd beyond
/// that only on long runs of one byte, which no log record is.
pub const MAX_EXPANSION: usize = 4096;
/// The most any record may declare (B), whatever the file's size.
pub const MAX_RECORD_BYTES: usize = 1 << 30;

/// The longest record a file of `file_len` bytes can hold: its own length expanded
/// [`MAX_EXPANSION`]-fold plus 1 MiB, at most [`MAX_RECORD_BYTES`].
pub fn record_limit(file_len: usize) -> usize {
    file_len
        .saturating_mul(MAX_EXPANSION)
        .saturating_add(1 << 20)
        .min(MAX_RECORD_BYTES)
}

/// One message as read: topic, schema name, log time (ns), payload.
pub struct RawMessage<'a> {
    /// Topic.
    pub topic: &'a str,
    /// Schema name (empty when none).
    pub schema: &'a str,
    /// Log time (ns).
    pub log_time: u64,
    /// Payload.
    pub data: &'a [u8],
}

/// Calls `each` for every message of `bytes` (a whole file, its magic checked by the caller) in file
/// order; returns why the read stopped early, or `None` when the file was read to its end.
pub fn for_each_message(bytes: &[u8], mut each: impl FnMut(RawMessage<'_>)) -> Option<String> {
    let options =
        LinearReaderOptions::default().with_record_length_limit(record_limit(bytes.len()));
    let mut reader = LinearReader::new_with_options(options);
    let mut pos = 0;
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channels: HashMap<u16, (String, u16)> = HashMap::new();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let take = n.min(bytes.len() - pos);
                reader.insert(take).copy_from_slice(&bytes[pos..pos + take]);
                reader.notify_read(take);
                pos += take;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(Record::Schema { header, .. }) => {
                        schemas.insert(header.id, header.name);
                    }
                    Ok(Record::Channel(c)) => {
                        channels.insert(c.id, (c.topic, c.schema_id));
                    }
                    Ok(Record::Message { header, data }) => {
                        let Some((topic, schema_id)) = channels.get(&header.channel_id) else {
                            return Some(format!(
                                "a message on channel {} before any channel record of that id",
                                header.channel_id
                            ));
                        };
                        each(RawMessage {
                            topic,
                            schema: schemas.get(schema_id).map_or("", String::as_str),
                            log_time: header.log_time,
                            data: &data,
                        });
                    }
                    Ok(_) => {}
                    Err(e) => return Some(e.to_string()),
                }
            }
            Err(e) => return Some(e.to_string()),
        }
    }
    None
}

/// Reads a file a user named whole, refusing at once what is not a regular file (a device such as
/// `/dev/zero`, a folder, a fifo), which would otherwise be read forever.
pub fn read_regular(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "it is a folder, a device, a fifo or a socket, not a regular file",
        ));
    }
    std::fs::read(path)
}
