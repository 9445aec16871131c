#pragma once
// cellpath.v1.CellService on gRPC's callback API: ListCells (what the cache knows, never
// waiting for a load) and GetCell (the cell, loaded on first use), each a UnaryCall.

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/cell_service.grpc.pb.h"
#include "server/server_call.h"

namespace cellpath::server {

class CellServiceImpl final : public v1::CellService::CallbackService {
 public:
  explicit CellServiceImpl(CallEnv* env) : env_(env) {}
  // The generated base keeps the sync-API signatures beside the callback ones.
  using v1::CellService::CallbackService::GetCell;
  using v1::CellService::CallbackService::ListCells;

  grpc::ServerUnaryReactor* ListCells(grpc::CallbackServerContext* context,
                                      const v1::ListCellsRequest* request,
                                      v1::ListCellsResponse* response) override;
  grpc::ServerUnaryReactor* GetCell(grpc::CallbackServerContext* context,
                                    const v1::GetCellRequest* request,
                                    v1::GetCellResponse* response) override;

 private:
  CallEnv* env_;
};

}  // namespace cellpath::server
