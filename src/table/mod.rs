//! Tidy tables and their writers (no physics here).
//!
//! A [`Table`] is a list of named, typed columns of equal length — one row per
//! observation, entity columns first (`subject, trial, condition, frame, time_s`, then
//! e.g. `joint, dof`), value columns after, as in `DESIGN.md` §6. Writers never leave a
//! half-written file that looks complete: they write `NAME.partial` and rename it into
//! place only after the last byte is flushed. [`MotFile`] writes OpenSim's `.mot`/`.sto`.
//!
//! CSV and Parquet carry the same schema: same column names in the same order, `F64` as
//! Float64, `I64` as Int64, `Str` as UTF-8 strings. They differ in one way only: CSV writes a
//! NaN (and ±∞) as an empty field, Parquet stores NaN as an IEEE-754 NaN value (not as a
//! Parquet null) and ±∞ as themselves. Nothing is ever written as null.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Errors writing (or reading back) tables.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("table '{table}': {problem}")]
    Schema { table: String, problem: String },
    #[error("table '{table}': column '{column}' has {len} rows, expected {expected}")]
    Ragged {
        table: String,
        column: String,
        len: usize,
        expected: usize,
    },
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Csv { path: String, source: csv::Error },
    #[error("cannot write {path}: {source}")]
    ParquetWrite {
        path: String,
        source: polars::error::PolarsError,
    },
    #[error("cannot read {path}: {source}")]
    ReadIo {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    ParquetRead {
        path: String,
        source: polars::error::PolarsError,
    },
    #[error("cannot read {path}: {problem}")]
    Unsupported { path: String, problem: String },
}

/// A typed column.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Floating-point values (NaN written as an empty field).
    F64(Vec<f64>),
    /// Integers.
    I64(Vec<i64>),
    /// Text.
    Str(Vec<String>),
    /// Text with few distinct values (identifiers, joint, DOF and marker names), each
    /// stored once: written exactly like [`Column::Str`] (files do not tell them apart;
    /// [`Table::read_parquet`] returns `Str`).
    Dict(Dict),
}

/// Dictionary-encoded text: `levels[codes[row]]` is the value of a row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dict {
    /// Distinct values, in order of first appearance.
    pub levels: Vec<String>,
    /// One index into `levels` per row.
    pub codes: Vec<u32>,
}

impl Dict {
    /// Empty, with room for `rows` rows.
    pub fn with_capacity(rows: usize) -> Self {
        Dict {
            levels: Vec::new(),
            codes: Vec::with_capacity(rows),
        }
    }

    /// `value` repeated for `rows` rows.
    pub fn repeat(value: &str, rows: usize) -> Self {
        Dict {
            levels: vec![value.to_string()],
            codes: vec![0; rows],
        }
    }

    /// Append a row. Tidy tables repeat values in runs (`trial`) or cycle through them in
    /// order (`joint` within a frame), so the previous row's value and the level after it
    /// are tried before a linear search.
    pub fn push(&mut self, value: &str) {
        if let Some(&last) = self.codes.last() {
            if self.levels[last as usize] == value {
                self.codes.push(last);
                return;
            }
            let next = (last as usize + 1) % self.levels.len();
            if self.levels[next] == value {
                self.codes.push(next as u32);
                return;
            }
        }
        let code = match self.levels.iter().position(|l| l == value) {
            Some(i) => i,
            None => {
                self.levels.push(value.to_string());
                self.levels.len() - 1
            }
        };
        self.codes.push(code as u32);
    }

    /// Value of row `r`.
    pub fn get(&self, r: usize) -> &str {
        &self.levels[self.codes[r] as usize]
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// True when there is no row.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::Str(v) => v.len(),
            Column::Dict(d) => d.len(),
        }
    }

    /// All rows as text (`None` for a numeric column).
    pub fn texts(&self) -> Option<Vec<&str>> {
        match self {
            Column::Str(v) => Some(v.iter().map(String::as_str).collect()),
            Column::Dict(d) => Some(
                d.codes
                    .iter()
                    .map(|&c| d.levels[c as usize].as_str())
                    .collect(),
            ),
            _ => None,
        }
    }
}

/// A named tidy table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Table name (`kinematics`, `marker_fit`, …).
    pub name: String,
    /// Column names, in order.
    pub names: Vec<String>,
    /// Columns, in the same order.
    pub columns: Vec<Column>,
}

impl Table {
    /// An empty table called `name`.
    pub fn new(name: &str) -> Self {
        Table {
            name: name.to_string(),
            ..Default::default()
        }
    }

    /// Append a column.
    pub fn push(&mut self, name: &str, col: Column) -> &mut Self {
        self.names.push(name.to_string());
        self.columns.push(col);
        self
    }

    /// Number of rows (of the first column).
    pub fn n_rows(&self) -> usize {
        self.columns.first().map(Column::len).unwrap_or(0)
    }

    /// Check there is one name per column, names are unique and every column has the
    /// same length.
    pub fn validate(&self) -> Result<(), TableError> {
        let schema = |problem: String| TableError::Schema {
            table: self.name.clone(),
            problem,
        };
        if self.names.len() != self.columns.len() {
            return Err(schema(format!(
                "{} column names for {} columns",
                self.names.len(),
                self.columns.len()
            )));
        }
        for (i, name) in self.names.iter().enumerate() {
            if self.names[..i].contains(name) {
                return Err(schema(format!("column name '{name}' appears twice")));
            }
        }
        let n = self.n_rows();
        for (name, c) in self.names.iter().zip(&self.columns) {
            if let Column::Dict(d) = c {
                if let Some(r) = d.codes.iter().position(|&c| c as usize >= d.levels.len()) {
                    return Err(schema(format!(
                        "column '{name}' row {r}: code {} but {} levels",
                        d.codes[r],
                        d.levels.len()
                    )));
                }
                for (i, l) in d.levels.iter().enumerate() {
                    if d.levels[..i].contains(l) {
                        return Err(schema(format!(
                            "column '{name}': level '{l}' appears twice"
                        )));
                    }
                }
            }
            if c.len() != n {
                return Err(TableError::Ragged {
                    table: self.name.clone(),
                    column: name.clone(),
                    len: c.len(),
                    expected: n,
                });
            }
        }
        Ok(())
    }

    /// Write as CSV (header row, NaN as empty field), atomically.
    ///
    /// RFC 4180: text fields are quoted only when they hold a comma, a quote or a
    /// line break (quotes doubled); floats in their shortest round-trip form (zmij, the Schubfach-based successor of ryu).
    /// Rows are formatted into a reused buffer, so nothing is allocated per field.
    pub fn write_csv(&self, path: &Path) -> Result<(), TableError> {
        atomic_write(path, |file| self.write_csv_to(file, path))
    }

    /// Write as CSV into `file` (named `path` in errors), not atomically: for callers
    /// that commit a whole folder at once.
    pub fn write_csv_to(
        &self,
        file: &mut impl std::io::Write,
        path: &Path,
    ) -> Result<(), TableError> {
        self.validate()?;
        {
            let io = |source| TableError::Io {
                path: path.display().to_string(),
                source,
            };
            let mut out: Vec<u8> = Vec::with_capacity(1 << 17);
            for (i, name) in self.names.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                push_text(&mut out, name);
            }
            out.push(b'\n');
            let mut fbuf = zmij::Buffer::new();
            let mut ibuf = itoa::Buffer::new();
            // Dictionary levels are CSV-encoded once.
            let encoded: Vec<Vec<Vec<u8>>> = self
                .columns
                .iter()
                .map(|c| match c {
                    Column::Dict(d) => d
                        .levels
                        .iter()
                        .map(|l| {
                            let mut e = Vec::new();
                            push_text(&mut e, l);
                            e
                        })
                        .collect(),
                    _ => Vec::new(),
                })
                .collect();
            for r in 0..self.n_rows() {
                for (i, c) in self.columns.iter().enumerate() {
                    if i > 0 {
                        out.push(b',');
                    }
                    match c {
                        Column::F64(v) if v[r].is_finite() => {
                            out.extend_from_slice(fbuf.format_finite(v[r]).as_bytes())
                        }
                        Column::F64(_) => {}
                        Column::I64(v) => out.extend_from_slice(ibuf.format(v[r]).as_bytes()),
                        Column::Str(v) => push_text(&mut out, &v[r]),
                        Column::Dict(d) => out.extend_from_slice(&encoded[i][d.codes[r] as usize]),
                    }
                }
                out.push(b'\n');
                if out.len() >= 1 << 16 {
                    file.write_all(&out).map_err(io)?;
                    out.clear();
                }
            }
            file.write_all(&out).map_err(io)
        }
    }
}

/// Append a CSV text field, quoted when needed.
fn push_text(out: &mut Vec<u8>, s: &str) {
    if s.bytes().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r')) {
        out.push(b'"');
        for b in s.bytes() {
            if b == b'"' {
                out.push(b'"');
            }
            out.push(b);
        }
        out.push(b'"');
    } else {
        out.extend_from_slice(s.as_bytes());
    }
}

impl Table {
    /// Write as Parquet (Snappy-compressed, chosen for write speed), atomically, with the same schema
    /// as [`Table::write_csv`]: `F64` → Float64 (NaN kept as NaN, never null), `I64` →
    /// Int64, `Str` → UTF-8 string.
    pub fn write_parquet(&self, path: &Path) -> Result<(), TableError> {
        atomic_write(path, |file| self.write_parquet_to(file, path))
    }

    /// Write as Parquet into `file` (named `path` in errors), not atomically.
    pub fn write_parquet_to(
        &self,
        file: &mut std::fs::File,
        path: &Path,
    ) -> Result<(), TableError> {
        self.validate()?;
        let err = |source| TableError::ParquetWrite {
            path: path.display().to_string(),
            source,
        };
        let mut df = self.to_polars().map_err(err)?;
        // Buffered: the encoder issues many small writes (one per page and header).
        let mut buf = std::io::BufWriter::with_capacity(1 << 17, file);
        let schema_entry = plain_arrow_schema_entry(&df);
        polars::prelude::ParquetWriter::new(&mut buf)
            .with_compression(polars::prelude::ParquetCompression::Snappy)
            .set_parallel(false)
            .with_key_value_metadata(Some(schema_entry))
            .finish(&mut df)
            .map(|_| ())
            .map_err(err)?;
        use std::io::Write;
        buf.flush().map_err(|source| TableError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Read a Parquet file written by [`Table::write_parquet`] (Float64, Int64 and string
    /// columns; nulls are read as NaN in Float64 columns and rejected elsewhere). The
    /// table is named after the file stem.
    pub fn read_parquet(path: &Path) -> Result<Table, TableError> {
        use polars::prelude::{DataType, ParquetReader, SerReader};
        let p = || path.display().to_string();
        let file =
            std::fs::File::open(path).map_err(|source| TableError::ReadIo { path: p(), source })?;
        let read_err = |source| TableError::ParquetRead { path: p(), source };
        let df = ParquetReader::new(file).finish().map_err(read_err)?;
        let mut t = Table::new(
            &path
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
        );
        for c in df.columns() {
            let name = c.name().to_string();
            let unsupported = |problem: String| TableError::Unsupported { path: p(), problem };
            let col = match c.dtype() {
                DataType::Float64 => Column::F64(
                    c.f64()
                        .map_err(read_err)?
                        .iter()
                        .map(|v| v.unwrap_or(f64::NAN))
                        .collect(),
                ),
                DataType::Int64 | DataType::String if c.null_count() > 0 => {
                    return Err(unsupported(format!(
                        "column '{name}' has {} null values",
                        c.null_count()
                    )));
                }
                DataType::Int64 => Column::I64(c.i64().map_err(read_err)?.no_null_iter().collect()),
                DataType::String => Column::Str(
                    c.str()
                        .map_err(read_err)?
                        .no_null_iter()
                        .map(str::to_string)
                        .collect(),
                ),
                // Dictionary text (written from `Column::Dict`) comes back as text.
                DataType::Enum(..) | DataType::Categorical(..) => {
                    if c.null_count() > 0 {
                        return Err(unsupported(format!(
                            "column '{name}' has {} null values",
                            c.null_count()
                        )));
                    }
                    let s = c.cast(&DataType::String).map_err(read_err)?;
                    Column::Str(
                        s.str()
                            .map_err(read_err)?
                            .no_null_iter()
                            .map(str::to_string)
                            .collect(),
                    )
                }
                other => {
                    return Err(unsupported(format!(
                        "column '{name}' has type {other}; tables hold Float64, Int64 and String"
                    )));
                }
            };
            t.push(&name, col);
        }
        Ok(t)
    }

    fn to_polars(&self) -> polars::prelude::PolarsResult<polars::prelude::DataFrame> {
        use polars::prelude::{Column as PlColumn, DataFrame};
        let cols = self
            .names
            .iter()
            .zip(&self.columns)
            .map(|(name, c)| match c {
                Column::F64(v) => Ok(PlColumn::new(name.as_str().into(), v.as_slice())),
                Column::I64(v) => Ok(PlColumn::new(name.as_str().into(), v.as_slice())),
                Column::Str(v) => Ok(PlColumn::new(name.as_str().into(), v.as_slice())),
                Column::Dict(d) => dict_to_polars(name, d),
            })
            .collect::<polars::prelude::PolarsResult<Vec<_>>>()?;
        DataFrame::new(self.n_rows(), cols)
    }
}

/// A dictionary column as a Polars `Enum` over its own levels: the codes carry over
/// unchanged as the Parquet dictionary indices (no per-row hashing of strings, no remap
/// to global ids). [`Table::write_parquet_to`] records the column in the file's Arrow
/// schema as a plain `dictionary<string>`, not as that `Enum`, so readers see an ordinary
/// dictionary-encoded text column: Polars reads it as a global `Categorical` and
/// concatenates or globs the files of different trials without a cast (per-file `Enum`
/// levels would not concatenate, pola-rs/polars#21720), pandas reads a `category`,
/// pyarrow a `dictionary<string>`.
fn dict_to_polars(name: &str, d: &Dict) -> polars::prelude::PolarsResult<polars::prelude::Column> {
    use polars::prelude::{
        Categorical8Type, Categorical16Type, Categorical32Type, CategoricalChunked,
        CategoricalPhysical, ChunkedArray, DataType, FrozenCategories, IntoColumn, IntoSeries,
    };
    let fcats = FrozenCategories::new(d.levels.iter().map(String::as_str))?;
    let physical = fcats.physical();
    let dtype = DataType::from_frozen_categories(fcats);
    let name = name.into();
    // `FrozenCategories` numbers the nth level n, so the codes carry over unchanged.
    let series = match physical {
        CategoricalPhysical::U8 => CategoricalChunked::<Categorical8Type>::from_cats_and_dtype(
            ChunkedArray::from_vec(name, d.codes.iter().map(|&c| c as u8).collect()),
            dtype,
        )
        .into_series(),
        CategoricalPhysical::U16 => CategoricalChunked::<Categorical16Type>::from_cats_and_dtype(
            ChunkedArray::from_vec(name, d.codes.iter().map(|&c| c as u16).collect()),
            dtype,
        )
        .into_series(),
        CategoricalPhysical::U32 => CategoricalChunked::<Categorical32Type>::from_cats_and_dtype(
            ChunkedArray::from_vec(name, d.codes.clone()),
            dtype,
        )
        .into_series(),
    };
    Ok(series.into_column())
}

/// The `ARROW:schema` entry of the Parquet footer for `df`, with Polars' own type
/// metadata removed from dictionary columns: they are written as `Enum`s
/// ([`dict_to_polars`]) but described as plain, unordered `dictionary<string>` columns.
fn plain_arrow_schema_entry(
    df: &polars::prelude::DataFrame,
) -> polars::io::parquet::write::KeyValueMetadata {
    use polars::prelude::{ArrowDataType, ArrowSchema, CompatLevel, SchemaExt};
    let schema: ArrowSchema = df
        .schema()
        .to_arrow(CompatLevel::newest())
        .iter_values()
        .map(|f| {
            let mut f = f.clone();
            if let ArrowDataType::Dictionary(key, value, _) = f.dtype {
                // An `Enum` is an ordered dictionary; these levels are in order of first
                // appearance only.
                f.dtype = ArrowDataType::Dictionary(key, value, false);
                f.metadata = None;
            }
            (f.name.clone(), f)
        })
        .collect();
    polars::io::parquet::write::KeyValueMetadata::Static(vec![
        polars_parquet::write::schema_to_metadata_key(&schema),
    ])
}

/// Write `path` through `path.partial` and rename it into place when complete.
pub fn atomic_write(
    path: &Path,
    body: impl FnOnce(&mut std::fs::File) -> Result<(), TableError>,
) -> Result<(), TableError> {
    let mut tmp = PathBuf::from(path);
    let mut name = tmp
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial");
    tmp.set_file_name(name);
    let io = |source| TableError::Io {
        path: path.display().to_string(),
        source,
    };
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    let res = body(&mut f).and_then(|()| f.sync_all().map_err(io));
    drop(f);
    match res {
        Ok(()) => std::fs::rename(&tmp, path).map_err(io),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// An OpenSim storage file (`.mot`, `.sto`) to write: a time column (6 decimals) and
/// one column per label (shortest round-trip form). `rows[k][c]` is column `c` at time
/// `time[k]`; NaN written as `nan`.
#[derive(Debug, Clone, Copy)]
pub struct MotFile<'a> {
    /// Header title (first line).
    pub title: &'a str,
    /// Time of each row (s).
    pub time: &'a [f64],
    /// Column labels after `time`.
    pub labels: &'a [String],
    /// One row per time.
    pub rows: &'a [Vec<f64>],
    /// Angles in degrees (`inDegrees=yes`).
    pub in_degrees: bool,
}

impl MotFile<'_> {
    /// Write to `path` atomically (temporary file, sync, rename).
    pub fn write(&self, path: &Path) -> Result<(), TableError> {
        atomic_write(path, |f| self.write_to(f, path))
    }

    /// Write into an open file (no temporary file, no sync: for outputs inside a
    /// folder that is itself renamed into place when complete). `path` names it in
    /// errors.
    pub fn write_to(&self, f: &mut std::fs::File, path: &Path) -> Result<(), TableError> {
        let MotFile {
            title: name,
            time,
            labels,
            rows,
            in_degrees,
        } = *self;
        use std::fmt::Write as _;
        let io = |source| TableError::Io {
            path: path.display().to_string(),
            source,
        };
        let width = rows.first().map_or(0, Vec::len) + 1;
        let mut s = String::with_capacity(64 + time.len() * width * 14);
        // Writing into a String cannot fail.
        let _ = write!(
            s,
            "{name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees={}\nendheader\ntime",
            time.len(),
            labels.len() + 1,
            if in_degrees { "yes" } else { "no" }
        );
        for l in labels {
            s.push('\t');
            s.push_str(l);
        }
        s.push('\n');
        // Shortest round-trip values (zmij): exact, and several times faster than fixed precision.
        let mut fbuf = zmij::Buffer::new();
        for (k, t) in time.iter().enumerate() {
            let _ = write!(s, "{t:.6}");
            for v in &rows[k] {
                s.push('\t');
                s.push_str(if v.is_finite() {
                    fbuf.format_finite(*v)
                } else if v.is_nan() {
                    "nan"
                } else if *v > 0.0 {
                    "inf"
                } else {
                    "-inf"
                });
            }
            s.push('\n');
        }
        f.write_all(s.as_bytes()).map_err(io)
    }
}
