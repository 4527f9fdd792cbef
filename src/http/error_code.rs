//! The machine-readable kinds of error answer: the `code` of every
//! `{code, message}` body. One enum, so that the OpenAPI document lists
//! exactly the codes the server can send (its schema is derived from it).

use serde::Serialize;
use utoipa::ToSchema;

/// What went wrong, for programs; the `message` beside it is for people.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// A worker upload whose `sha256` is not 64 lowercase hex digits.
    BadChecksum,
    /// A worker upload whose `solve_seconds`, `increment` or `u` is out of range.
    BadCompletion,
    /// The Idempotency-Key header is not 1 to 255 visible ASCII characters.
    BadIdempotencyKey,
    /// A worker progress report with a negative increment or a non-finite u.
    BadProgress,
    /// A query string that does not parse or is out of range.
    BadQuery,
    /// A request the server cannot read (other 4xx).
    BadRequest,
    /// A claim with a Slurm job id that is not 1 to 64 visible ASCII characters.
    BadSlurmJobId,
    /// A claim with a worker name that is not 1 to 200 visible ASCII characters or starts with local:.
    BadWorkerName,
    /// The request body is over the limit (1 MiB outside the worker routes).
    BodyTooLarge,
    /// Too many requests at once; retry after the Retry-After seconds.
    Busy,
    /// The uploaded result does not match its checksum.
    ChecksumMismatch,
    /// A grid or zip list without values.
    EmptyList,
    /// The Host header does not name this server.
    ForeignHost,
    /// A POST from a web page of another origin.
    ForeignOrigin,
    /// The request head is over the limit.
    HeadersTooLarge,
    /// The Idempotency-Key was used with another body.
    IdempotencyKeyReused,
    /// The server failed; its log has the details.
    Internal,
    /// The body is not a JSON object of the expected shape.
    InvalidBody,
    /// A worker failure whose code is not 1 to 40 lowercase letters and underscores.
    InvalidErrorCode,
    /// A measured file of a discrepancy request that does not parse (file and line named).
    InvalidMeasuredFile,
    /// A sweep or file name that is empty, too long or holds control characters.
    InvalidName,
    /// Job parameters outside their ranges (errors lists each).
    InvalidParams,
    /// An uploaded result file that is not a readable result.
    InvalidResult,
    /// The worker no longer holds the job: drop it.
    LeaseLost,
    /// The route does not take this method.
    MethodNotAllowed,
    /// A request without a Host header.
    MissingHost,
    /// A discrepancy request without measured files.
    NoMeasuredFiles,
    /// There is no such route.
    NoRoute,
    /// The job parameters cannot be exported as a CalculiX deck.
    NotExportable,
    /// The discrepancy workflow has not finished.
    NotFinished,
    /// There is no such sweep, job or workflow.
    NotFound,
    /// A parameter varied in more than one of grid, zip and cases.
    OverlappingField,
    /// The request body did not arrive within the upload timeout.
    RequestTimeout,
    /// The job succeeded but its result file is gone.
    ResultMissing,
    /// The job has not succeeded (yet).
    ResultNotReady,
    /// An uploaded result over the limit.
    ResultTooLarge,
    /// A worker of another solver version.
    SolverVersionMismatch,
    /// The sweep expands to more jobs than allowed.
    SweepTooLarge,
    /// A discrepancy request with more measured files than allowed.
    TooManyFiles,
    /// The token is missing or wrong.
    Unauthorized,
    /// The server cannot take the request now.
    Unavailable,
    /// A field the request type does not have (field names it).
    UnknownField,
    /// A request the server understands but cannot process (other 422).
    Unprocessable,
    /// The request body could not be read.
    UnreadableBody,
    /// A POST body that is not application/json.
    UnsupportedMediaType,
    /// Another upload of the same job is in progress.
    UploadInProgress,
    /// The upload ended before its declared length.
    UploadInterrupted,
    /// The upload did not finish in time.
    UploadTimeout,
    /// The discrepancy workflow failed (its error says why).
    WorkflowFailed,
    /// The discrepancy workflow could run more simulations than a sweep may have.
    WorkflowTooLarge,
    /// Zip lists of different lengths.
    ZipLengthMismatch,
}
