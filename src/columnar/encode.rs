//! Encoding `points.parquet`: the schema of a results header, blocks of
//! rows by column, and row groups encoded on their own and placed anywhere
//! in a file.
//!
//! A row group is encoded into memory by the parquet crate's writer (as the
//! only row group of a throw-away file), and its column chunks are then
//! copied to where it goes in the real file, with the offsets in its
//! metadata shifted by the difference. Page headers hold no absolute
//! offsets, so the bytes are the same wherever the group lands. That is
//! what lets a resumed run continue a file whose writer is gone.

use crate::table::Layout;
use parquet::basic::{Compression, Encoding, LogicalType, Repetition, Type as Physical};
use parquet::column::writer::ColumnWriter;
use parquet::data_type::ByteArray;
use parquet::errors::ParquetError;
use parquet::file::metadata::ParquetMetaDataWriter;
use parquet::file::metadata::{FileMetaData, ParquetMetaData, RowGroupMetaData};
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterPropertiesPtr};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{SchemaDescriptor, Type, TypePtr};
use std::sync::Arc;

/// The 4-byte magic that opens and closes a Parquet file.
pub const MAGIC: &[u8; 4] = b"PAR1";

/// One column of a block of rows.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// A number per row; NaN (and ±∞) is written as null, as CSV leaves
    /// such a cell empty.
    Number(Vec<f64>),
    /// `stable`.
    Flag(Vec<bool>),
    /// `status` (or any text column of a foreign file).
    Text(Vec<ByteArray>),
}

impl Column {
    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        match self {
            Column::Number(v) => v.len(),
            Column::Flag(v) => v.len(),
            Column::Text(v) => v.len(),
        }
    }

    /// An empty column of the kind column `k` of a results file with
    /// `layout` has.
    fn for_name(layout: &Layout, k: usize) -> Column {
        if layout.stable == Some(k) {
            Column::Flag(Vec::new())
        } else if layout.status == Some(k) {
            Column::Text(Vec::new())
        } else {
            Column::Number(Vec::new())
        }
    }
}

/// A block of consecutive rows of a results file, column by column in
/// header order.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    pub data: Vec<Column>,
}

impl Columns {
    /// No rows, the columns of `header` (`stable` a flag, `status` text,
    /// every other column a number).
    pub fn empty(header: &[String]) -> Columns {
        let layout = Layout::of(header);
        Columns {
            data: (0..header.len())
                .map(|k| Column::for_name(&layout, k))
                .collect(),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Column::len)
    }

    /// The first `rows` rows of every column moved out into a block of
    /// their own (all of them without a copy).
    pub fn split_front(&mut self, rows: usize) -> Columns {
        fn front<T>(v: &mut Vec<T>, rows: usize) -> Vec<T> {
            if rows == v.len() {
                std::mem::take(v)
            } else {
                v.drain(..rows).collect()
            }
        }
        let data = self
            .data
            .iter_mut()
            .map(|c| match c {
                Column::Number(v) => Column::Number(front(v, rows)),
                Column::Flag(v) => Column::Flag(front(v, rows)),
                Column::Text(v) => Column::Text(front(v, rows)),
            })
            .collect();
        Columns { data }
    }

    /// Makes room for `rows` more rows in every column.
    pub fn reserve(&mut self, rows: usize) {
        for c in &mut self.data {
            match c {
                Column::Number(v) => v.reserve(rows),
                Column::Flag(v) => v.reserve(rows),
                Column::Text(v) => v.reserve(rows),
            }
        }
    }

    /// Appends the rows of `other` (the same columns); into an empty block
    /// they are moved, not copied.
    pub fn extend(&mut self, other: Columns) {
        fn append<T>(a: &mut Vec<T>, b: Vec<T>) {
            if a.is_empty() {
                *a = b;
            } else {
                a.extend(b);
            }
        }
        for (c, o) in self.data.iter_mut().zip(other.data) {
            match (c, o) {
                (Column::Number(a), Column::Number(b)) => append(a, b),
                (Column::Flag(a), Column::Flag(b)) => append(a, b),
                (Column::Text(a), Column::Text(b)) => append(a, b),
                _ => unreachable!("blocks of one header have the same columns"),
            }
        }
    }
}

/// The Parquet schema of a results header: `stable` a required boolean,
/// `status` a required UTF-8 string, every other column an optional double
/// (null where the CSV cell is empty).
pub fn schema_of(header: &[String]) -> TypePtr {
    let kinds = Columns::empty(header).data;
    let fields = header
        .iter()
        .zip(&kinds)
        .map(|(name, kind)| {
            let field = match kind {
                Column::Flag(_) => Type::primitive_type_builder(name, Physical::BOOLEAN)
                    .with_repetition(Repetition::REQUIRED),
                Column::Text(_) => Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_repetition(Repetition::REQUIRED)
                    .with_logical_type(Some(LogicalType::String)),
                Column::Number(_) => Type::primitive_type_builder(name, Physical::DOUBLE)
                    .with_repetition(Repetition::OPTIONAL),
            };
            Arc::new(field.build().expect("a primitive column"))
        })
        .collect();
    Arc::new(
        Type::group_type_builder("points")
            .with_fields(fields)
            .build()
            .expect("a flat schema"),
    )
}

/// The `created_by` of regenopt's Parquet files.
fn created_by() -> String {
    format!("regenopt {}", env!("CARGO_PKG_VERSION"))
}

/// How regenopt writes Parquet: plain encoding, no compression (a design
/// point's numbers do not compress much, and the file is written at the
/// sweep's speed), no statistics, page index or bloom filter (min/max
/// statistics tripled the encoding time of a row group, measured: 14
/// double columns of 65 536 rows took 5.9 ms with them, 2.0 ms without).
pub fn writer_properties() -> WriterPropertiesPtr {
    Arc::new(
        WriterProperties::builder()
            .set_created_by(created_by())
            .set_dictionary_enabled(false)
            .set_encoding(Encoding::PLAIN)
            .set_compression(Compression::UNCOMPRESSED)
            .set_statistics_enabled(EnabledStatistics::None)
            .set_offset_index_disabled(true)
            .set_max_row_group_row_count(None)
            .build(),
    )
}

/// A row group encoded on its own: its column chunks
/// ([`EncodedGroup::data`]), and its metadata with offsets as if the chunks
/// began at byte [`MAGIC`]`.len()` of a file.
pub struct EncodedGroup {
    /// The throw-away file the group was encoded in.
    file: Vec<u8>,
    pub meta: RowGroupMetaData,
}

impl EncodedGroup {
    /// The group's column chunks.
    pub fn data(&self) -> &[u8] {
        let start = MAGIC.len();
        &self.file[start..start + self.meta.compressed_size() as usize]
    }
}

fn mismatch(k: usize) -> ParquetError {
    ParquetError::General(format!("column {k}: its values do not match the schema"))
}

/// Encodes `block` (the columns of `schema`) as one row group.
pub fn encode_group(
    schema: &TypePtr,
    props: &WriterPropertiesPtr,
    block: &Columns,
) -> Result<EncodedGroup, ParquetError> {
    // Sized for the plain encoding (8 bytes a number, a few for a status),
    // so the buffer is not regrown and copied as the chunks are written.
    let capacity = block.rows() * (8 * block.data.len() + 8) + (1 << 16);
    let buffer = Vec::with_capacity(capacity);
    let mut file = SerializedFileWriter::new(buffer, schema.clone(), props.clone())?;
    let mut group = file.next_row_group()?;
    let mut all_present: Option<Vec<i16>> = None;
    let mut k = 0;
    while let Some(mut column) = group.next_column()? {
        let data = block.data.get(k).ok_or_else(|| mismatch(k))?;
        match (data, column.untyped()) {
            (Column::Number(v), ColumnWriter::DoubleColumnWriter(w)) => {
                // A fold, not `all`: no early exit, so it vectorises.
                if v.iter().fold(true, |all, x| all & x.is_finite()) {
                    // Every value present (the usual column): written where
                    // it lies, with the group's shared all-present levels.
                    let ones = all_present.get_or_insert_with(|| vec![1; v.len()]);
                    w.write_batch(v, Some(ones), None)?;
                } else {
                    let present: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
                    let levels: Vec<i16> = v.iter().map(|x| x.is_finite() as i16).collect();
                    w.write_batch(&present, Some(&levels), None)?;
                }
            }
            (Column::Flag(v), ColumnWriter::BoolColumnWriter(w)) => {
                w.write_batch(v, None, None)?;
            }
            (Column::Text(v), ColumnWriter::ByteArrayColumnWriter(w)) => {
                w.write_batch(v, None, None)?;
            }
            _ => return Err(mismatch(k)),
        }
        column.close()?;
        k += 1;
    }
    let meta = Arc::unwrap_or_clone(group.close()?);
    let file = file.into_inner()?;
    if MAGIC.len() + meta.compressed_size() as usize > file.len() {
        return Err(ParquetError::General(
            "row group larger than its file".into(),
        ));
    }
    Ok(EncodedGroup { file, meta })
}

/// `meta` (of an [`EncodedGroup`]) for the group placed at byte `offset` of
/// its file as the `ordinal`-th row group.
pub fn placed(
    meta: &RowGroupMetaData,
    offset: u64,
    ordinal: usize,
) -> Result<RowGroupMetaData, ParquetError> {
    let shift = offset as i64 - MAGIC.len() as i64;
    let columns = meta
        .columns()
        .iter()
        .map(|c| {
            c.clone()
                .into_builder()
                .set_data_page_offset(c.data_page_offset() + shift)
                .set_dictionary_page_offset(c.dictionary_page_offset().map(|o| o + shift))
                .set_index_page_offset(c.index_page_offset().map(|o| o + shift))
                .build()
        })
        .collect::<Result<Vec<_>, _>>()?;
    let start = meta.file_offset().unwrap_or(MAGIC.len() as i64) + shift;
    meta.clone()
        .into_builder()
        .set_column_metadata(columns)
        .set_file_offset(start)
        .set_ordinal(ordinal as i32)
        .build()
}

/// Where a placed row group's bytes end in its file.
pub fn group_end(meta: &RowGroupMetaData) -> u64 {
    (meta.file_offset().unwrap_or(0) + meta.compressed_size()) as u64
}

/// The footer of a file of `groups` (placed) over `schema`: the file
/// metadata, its length and the closing magic.
pub fn footer(schema: &TypePtr, groups: &[RowGroupMetaData]) -> Result<Vec<u8>, ParquetError> {
    let rows = groups.iter().map(|g| g.num_rows()).sum();
    let descr = Arc::new(SchemaDescriptor::new(schema.clone()));
    let file = FileMetaData::new(1, rows, Some(created_by()), None, descr, None);
    let metadata = ParquetMetaData::new(file, groups.to_vec());
    let mut out = Vec::new();
    ParquetMetaDataWriter::new(&mut out, &metadata).finish()?;
    Ok(out)
}

/// `meta` as a footer stores it: written and read back. A resumed file's
/// groups come from the footer file of the last commit, so every group is
/// kept in this form (the reader leaves out optional parts, such as level
/// histograms, that the encoder records), and a resumed file's footer is
/// the uninterrupted one's, byte for byte.
pub fn as_stored(
    schema: &TypePtr,
    meta: RowGroupMetaData,
) -> Result<RowGroupMetaData, ParquetError> {
    let mut groups = groups_of_footer(&footer(schema, &[meta])?)?;
    groups
        .pop()
        .ok_or_else(|| ParquetError::General("a footer without its row group".into()))
}

/// The row groups of a footer written by [`footer`].
pub fn groups_of_footer(bytes: &[u8]) -> Result<Vec<RowGroupMetaData>, ParquetError> {
    if bytes.len() < 8 || &bytes[bytes.len() - 4..] != MAGIC {
        return Err(ParquetError::General("not a Parquet footer".into()));
    }
    let len = u32::from_le_bytes(bytes[bytes.len() - 8..bytes.len() - 4].try_into().unwrap());
    let start = (bytes.len() - 8)
        .checked_sub(len as usize)
        .ok_or_else(|| ParquetError::General("footer length out of range".into()))?;
    let meta = parquet::file::metadata::ParquetMetaDataReader::decode_metadata(
        &bytes[start..bytes.len() - 8],
    )?;
    Ok(meta.row_groups().to_vec())
}
