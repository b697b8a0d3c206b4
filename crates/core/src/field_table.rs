//! The table of averaged fields that the averaging engine produces and the field writers
//! (CSV, VTK, MercuryCG `.stat`) consume: one row per (time, probe), named columns.
//!
//! Column order: `t`, the probe coordinates (`x y z`, or `r theta z` for cylindrical probes),
//! then each field's components in the order of [`FieldTable::fields`]; a tensor field `NAME`
//! has the columns `NAME_ab`, a the first index, row-major.

/// Where one field's columns are in a [`FieldTable`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldColumns {
    /// The field's name as written in configs and column headers (`rho`, `T_c`, …).
    pub name: String,
    /// Index of its first column.
    pub start: usize,
    /// Number of columns (1 scalar, 3 vector, 9 tensor).
    pub width: usize,
}

/// The averager's output: one row per (time, probe), named columns.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldTable {
    /// Column names: `t`, the probe coordinates, then the field components.
    pub columns: Vec<String>,
    /// Rows of values, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
    /// The fields in the table, in column order.
    pub fields: Vec<FieldColumns>,
}

impl FieldTable {
    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of one column.
    pub fn values(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.column(name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Value at a row by column name (panics on an unknown name: for tests and examples).
    pub fn get(&self, row: usize, name: &str) -> f64 {
        let k = self
            .column(name)
            .unwrap_or_else(|| panic!("no column '{name}' in {:?}", self.columns));
        self.rows[row][k]
    }

    /// The columns of the field called `name`, if the table has it.
    pub fn field(&self, name: &str) -> Option<&FieldColumns> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// Index of the first field column (after `t` and the coordinates); the column count when
    /// the table has no field.
    pub fn first_field_column(&self) -> usize {
        self.fields.first().map_or(self.columns.len(), |f| f.start)
    }
}
