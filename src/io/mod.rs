//! Writers and readers: OpenFOAM polyMesh, VTU for ParaView, JSON report.
