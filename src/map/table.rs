//! A map's rows as typed columns, in `map.csv`'s order: the one form `map.csv` and
//! `map.parquet` are written from and read back into (for the CLI, `batch` and Python).

use std::path::Path;
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType, ZstdLevel};
use parquet::data_type::{ByteArray, ByteArrayType, FloatType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;

use crate::error::{Error, Result};

/// The columns that hold whole numbers: the pose index and its grid position.
pub const INT_COLUMNS: [&str; 4] = ["pose", "shell", "dir", "roll"];

/// Columns that hold text: the status and, from a poses file, columns carried through.
pub const TEXT_COLUMNS: [&str; 1] = ["status"];

/// One column's values.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Whole numbers (`pose`, `shell`, `dir`, `roll`).
    Int(Vec<i64>),
    /// f32 figures.
    Float(Vec<f32>),
    /// Text (`status`, extra input columns).
    Text(Vec<String>),
}

impl Column {
    /// The number of values.
    pub fn len(&self) -> usize {
        match self {
            Column::Int(v) => v.len(),
            Column::Float(v) => v.len(),
            Column::Text(v) => v.len(),
        }
    }

    /// Whether the column has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values as f32, for a numeric column.
    pub fn as_f32(&self) -> Option<Vec<f32>> {
        match self {
            Column::Int(v) => Some(v.iter().map(|x| *x as f32).collect()),
            Column::Float(v) => Some(v.clone()),
            Column::Text(_) => None,
        }
    }

    fn cell(&self, row: usize, out: &mut String) {
        use std::fmt::Write as _;
        match self {
            Column::Int(v) => {
                let _ = write!(out, "{}", v[row]);
            }
            // Display of f32 (the shortest text that reads back as the same f32), faster.
            Column::Float(v) => crate::map::decimal::push_f32(out, v[row]),
            Column::Text(v) => out.push_str(&v[row]),
        }
    }
}

/// Named columns of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names, in order.
    pub names: Vec<String>,
    /// The columns, in the same order.
    pub columns: Vec<Column>,
}

fn parquet_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::parse(path, "parquet", e.to_string())
}

impl Table {
    /// Rows (0 for a table without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    /// Appends a column.
    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        self.names.push(name.into());
        self.columns.push(column);
    }

    /// A column by name.
    pub fn get(&self, name: &str) -> Option<&Column> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }

    /// The table as CSV, the bytes `csv::Writer`'s defaults give: a header line, then one
    /// line per row; a field with a comma, a quote, CR or LF quoted (its quotes doubled).
    /// Rows are formatted in parallel, a block each, and joined.
    pub fn to_csv(&self) -> String {
        use rayon::prelude::*;
        fn field(out: &mut String, text: &str) {
            if text
                .bytes()
                .any(|b| matches!(b, b',' | b'"' | b'\r' | b'\n'))
            {
                out.push('"');
                out.push_str(&text.replace('"', "\"\""));
                out.push('"');
            } else {
                out.push_str(text);
            }
        }
        // csv::Writer writes a record of one empty field as "".
        let end = |out: &mut String, line_start: usize| {
            if out.len() == line_start {
                out.push_str("\"\"");
            }
            out.push('\n');
        };
        let block = |rows: std::ops::Range<usize>, header: bool| -> String {
            let mut out = String::with_capacity(rows.len() * 12 * self.columns.len() + 64);
            if header {
                for (i, name) in self.names.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    field(&mut out, name);
                }
                end(&mut out, 0);
            }
            for row in rows {
                let line_start = out.len();
                for (i, c) in self.columns.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    match c {
                        Column::Text(v) => field(&mut out, &v[row]),
                        _ => c.cell(row, &mut out),
                    }
                }
                end(&mut out, line_start);
            }
            out
        };
        const ROWS: usize = 4096;
        let n = self.rows();
        let blocks: Vec<String> = (0..n.div_ceil(ROWS).max(1))
            .into_par_iter()
            .map(|b| block(b * ROWS..((b + 1) * ROWS).min(n), b == 0))
            .collect();
        blocks.concat()
    }

    /// Reads a `map.csv`: [`INT_COLUMNS`] as whole numbers (when they are), [`TEXT_COLUMNS`]
    /// and every column with a value that is not a number as text, the rest as f32.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        Self::read_csv_from(path, file)
    }

    /// [`Table::read_csv`] of CSV text from `input` (`path` names it in messages).
    pub fn read_csv_from(path: &Path, input: impl std::io::Read) -> Result<Self> {
        let mut reader = csv::Reader::from_reader(input);
        let names: Vec<String> = reader
            .headers()
            .map_err(|e| Error::parse(path, "header", e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut cells: Vec<Vec<String>> = vec![Vec::new(); names.len()];
        for (row, record) in reader.records().enumerate() {
            let record = record
                .map_err(|e| Error::parse(path, format!("line {}", row + 2), e.to_string()))?;
            for (i, c) in cells.iter_mut().enumerate() {
                c.push(record.get(i).unwrap_or("").to_string());
            }
        }
        let mut table = Table::default();
        for (name, values) in names.into_iter().zip(cells) {
            let ints = INT_COLUMNS
                .contains(&name.as_str())
                .then(|| {
                    values
                        .iter()
                        .map(|v| v.parse::<i64>().ok())
                        .collect::<Option<Vec<_>>>()
                })
                .flatten();
            let floats = || {
                values
                    .iter()
                    .map(|v| v.parse::<f32>().ok())
                    .collect::<Option<Vec<_>>>()
            };
            let column = match ints {
                Some(v) => Column::Int(v),
                None if TEXT_COLUMNS.contains(&name.as_str()) => Column::Text(values),
                None => floats().map_or(Column::Text(values), Column::Float),
            };
            table.push(name, column);
        }
        Ok(table)
    }

    /// Writes the table as Parquet: whole numbers as INT64, figures as FLOAT, text as UTF-8
    /// strings, zstd-compressed, one row group.
    pub fn write_parquet(&self, path: &Path) -> Result<()> {
        let bytes = self.to_parquet().map_err(|e| parquet_error(path, e))?;
        crate::base::files::write_atomic(path, &bytes)
    }

    /// The table as the bytes of a Parquet file, as [`Table::write_parquet`] writes it.
    pub fn to_parquet_bytes(&self) -> Result<Vec<u8>> {
        self.to_parquet()
            .map_err(|e| parquet_error(Path::new("(parquet)"), e))
    }

    fn to_parquet(&self) -> parquet::errors::Result<Vec<u8>> {
        let mut fields = Vec::with_capacity(self.columns.len());
        for (name, c) in self.names.iter().zip(&self.columns) {
            let builder = match c {
                Column::Int(_) => Type::primitive_type_builder(name, PhysicalType::INT64),
                Column::Float(_) => Type::primitive_type_builder(name, PhysicalType::FLOAT),
                Column::Text(_) => Type::primitive_type_builder(name, PhysicalType::BYTE_ARRAY)
                    .with_logical_type(Some(LogicalType::String)),
            };
            fields.push(Arc::new(
                builder.with_repetition(Repetition::REQUIRED).build()?,
            ));
        }
        let schema = Arc::new(
            Type::group_type_builder("graspmap")
                .with_fields(fields)
                .build()?,
        );
        let props = Arc::new(
            WriterProperties::builder()
                .set_compression(Compression::ZSTD(ZstdLevel::default()))
                .build(),
        );
        let mut out = Vec::new();
        let mut writer = SerializedFileWriter::new(&mut out, schema, props)?;
        let mut group = writer.next_row_group()?;
        for c in &self.columns {
            let mut w = group
                .next_column()?
                .expect("one column writer per schema field");
            match c {
                Column::Int(v) => {
                    w.typed::<Int64Type>().write_batch(v, None, None)?;
                }
                Column::Float(v) => {
                    w.typed::<FloatType>().write_batch(v, None, None)?;
                }
                Column::Text(v) => {
                    let bytes: Vec<ByteArray> =
                        v.iter().map(|s| ByteArray::from(s.as_str())).collect();
                    w.typed::<ByteArrayType>().write_batch(&bytes, None, None)?;
                }
            }
            w.close()?;
        }
        group.close()?;
        writer.close()?;
        Ok(out)
    }

    /// Reads a Parquet file written by [`Table::write_parquet`] (or any file of INT64,
    /// FLOAT and string columns).
    pub fn read_parquet(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let reader = SerializedFileReader::new(file).map_err(|e| parquet_error(path, e))?;
        let schema = reader.metadata().file_metadata().schema_descr_ptr();
        let mut table = Table::default();
        for col in schema.columns() {
            let column = match col.physical_type() {
                PhysicalType::INT64 | PhysicalType::INT32 => Column::Int(Vec::new()),
                PhysicalType::FLOAT | PhysicalType::DOUBLE => Column::Float(Vec::new()),
                _ => Column::Text(Vec::new()),
            };
            table.push(col.name(), column);
        }
        let rows = reader
            .get_row_iter(None)
            .map_err(|e| parquet_error(path, e))?;
        for row in rows {
            let row = row.map_err(|e| parquet_error(path, e))?;
            for ((_, field), column) in row.get_column_iter().zip(&mut table.columns) {
                match (column, field) {
                    (Column::Int(v), Field::Long(x)) => v.push(*x),
                    (Column::Int(v), Field::Int(x)) => v.push(*x as i64),
                    (Column::Float(v), Field::Float(x)) => v.push(*x),
                    (Column::Float(v), Field::Double(x)) => v.push(*x as f32),
                    (Column::Text(v), Field::Str(x)) => v.push(x.clone()),
                    (_, other) => {
                        return Err(parquet_error(path, format!("unexpected value {other}")))
                    }
                }
            }
        }
        Ok(table)
    }
}

#[cfg(test)]
mod tests {
    use super::{Column, Table};

    /// What one `csv::Writer` writes for `t`, every figure through `Display`.
    fn one_writer(t: &Table) -> String {
        let mut one = csv::Writer::from_writer(Vec::new());
        one.write_record(&t.names).unwrap();
        for row in 0..t.rows() {
            for c in &t.columns {
                let cell = match c {
                    Column::Int(v) => v[row].to_string(),
                    Column::Float(v) => v[row].to_string(),
                    Column::Text(v) => v[row].clone(),
                };
                one.write_field(&cell).unwrap();
            }
            one.write_record(None::<&[u8]>).unwrap();
        }
        String::from_utf8(one.into_inner().unwrap()).unwrap()
    }

    #[test]
    fn rows_formatted_in_blocks_join_into_one_writers_bytes() {
        let n = 10_001;
        let mut t = Table::default();
        t.push("pose", Column::Int((0..n as i64).collect()));
        t.push(
            "px",
            Column::Float((0..n).map(|i| (i as f32 * 0.37).sin() * 1e-3).collect()),
        );
        let texts = [
            "a, \"b\" {i}\nc",
            "plain {i}",
            "",
            "cr\r{i}",
            "q\"",
            "tab\t{i}",
        ];
        t.push(
            "note, \"quoted\"",
            Column::Text(
                (0..n)
                    .map(|i| texts[i % texts.len()].replace("{i}", &i.to_string()))
                    .collect(),
            ),
        );
        let want = one_writer(&t);
        assert_eq!(t.to_csv(), want);
        assert!(want.contains("\"a, \"\"b\"\" 6\nc\""));
        let mut lone = Table::default();
        lone.push(
            "",
            Column::Text(vec![String::new(), "x".into(), String::new()]),
        );
        assert_eq!(lone.to_csv(), one_writer(&lone));
        assert_eq!(lone.to_csv(), "\"\"\n\"\"\nx\n\"\"\n");
    }
}
